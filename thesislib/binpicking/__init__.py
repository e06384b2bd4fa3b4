"""Bin picking in clutter (thesis Chapter 3): simulated scenes, data sets, the detector, the
relationship models and the picking episodes. Its public names (``simulate_scene``,
``generate_dataset``, ...) load on first use, so that the chapter objects load without pybullet or
torch.

- :mod:`thesislib.binpicking.chapters` -- The chapter objects of notebooks 02 (simulated bins), 03
  (relationship models) and 09 (picking order): their parameters, metrics, claims;
- :mod:`thesislib.binpicking.checkpoints` -- Trained weights kept on disk beside what they were
  trained from, written atomically and checked when read (the detector cache and the relationship-
  model cache of notebooks 03 and 09);
- :mod:`thesislib.binpicking.detection` -- The object detector of Chapter 3 (notebook 03): the
  class-agnostic Faster R-CNN, its RoI pooling for the CPU, and the detector trained once and kept;
- :mod:`thesislib.binpicking.picking` -- Picking in the simulator (notebook 09, beyond the thesis):
  the policies' names, an episode of lifting objects until the target comes free, and the episodes
  as jobs;
- :mod:`thesislib.binpicking.pipeline` -- Notebook 03's experiment as jobs (:mod:`thesislib.jobs`),
  shared with notebook 09, which picks with the very models notebook 03 trained and reports on;
- :mod:`thesislib.binpicking.relations` -- The relationship modules of Chapter 3 (notebook 03,
  thesis Sections 3.3-3.5): the edge boxes, the VMRN-like baseline and the graph network, their
  training and scoring, and the ablation's pieces;
- :mod:`thesislib.binpicking.report` -- What notebook 03 reports, computed from its jobs' outputs
  (:mod:`thesislib.binpicking.pipeline`): the data and the detector's scores, each run's metrics,
  the comparisons through :mod:`thesislib.stats`, the ablation, the hard cases, the lift label and
  the prediction times. The notebook holds the narrative, the calls, the tables and the plots;
- :mod:`thesislib.binpicking.sim` -- The simulated bins of notebook 02 (thesis Section 3.2): the
  objects, the scenes and their obstruction labels, the data sets written in shards, their label
  statistics and figures;
- :mod:`thesislib.binpicking.sources` -- Where notebook 03's scenes come from: our simulated bins,
  VMRD, or a COCO-style file;
- :mod:`thesislib.binpicking.summaries` -- The closing summaries of notebooks 03 and 09, computed
  from their metrics alone, worded from the verdicts (:func:`thesislib.claims.in_words`): no line
  ranks policies or models by their means; ``tests/test_summaries.py`` feeds them inconclusive
  comparisons.
"""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "BinSceneDataset": ".sim.dataset", "generate_dataset": ".sim.dataset", "FAMILIES": ".sim.scenes",
    "Scene": ".sim.scenes", "SceneConfig": ".sim.scenes", "simulate_scene": ".sim.scenes"
}
__all__ = ["BinSceneDataset", "generate_dataset", "FAMILIES", "Scene", "SceneConfig", "simulate_scene"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
