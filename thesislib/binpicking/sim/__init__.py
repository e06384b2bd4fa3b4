"""The simulated bins of notebook 02 (thesis Section 3.2): the objects, the scenes and their
obstruction labels, the data sets written in shards, their label statistics and figures.

Its modules:

- :mod:`thesislib.binpicking.sim.dataset` -- Data sets of simulated scenes: written in shards,
  atomically and resumably, read by a torch ``Dataset``;
- :mod:`thesislib.binpicking.sim.label_stats` -- Statistics of a data set of simulated scenes, and
  re-thresholding of its labels;
- :mod:`thesislib.binpicking.sim.objects` -- The objects dropped into the simulated bins;
- :mod:`thesislib.binpicking.sim.plot` -- Figures of simulated scenes: graphs over images, overlaps,
  enlarged crops;
- :mod:`thesislib.binpicking.sim.scenes` -- Simulated cluttered scenes with directed obstruction
  labels (thesis Section 3.2).
"""
