"""Bin picking in clutter (thesis Chapter 3): simulated scenes, data sets, the detector, the
relationship models and the picking episodes. Its public names (``simulate_scene``,
``generate_dataset``, ...) load on first use, so that the chapter objects load without pybullet or
torch.

- :mod:`thesislib.binpicking.chapters` -- The chapter objects of notebooks 02 (simulated bins), 03
  (relationship models) and 09 (picking order): their parameters, metrics, claims;
- :mod:`thesislib.binpicking.checkpoints` -- Trained weights kept on disk beside what they were
  trained from, written atomically and checked when read (the detector cache and the
  relationship-model cache of notebooks 03 and 09);
- :mod:`thesislib.binpicking.dataset` -- Data sets of simulated scenes: written in shards,
  atomically and resumably, read by a torch ``Dataset``;
- :mod:`thesislib.binpicking.detector` -- The object detector ``D_V`` of Chapter 3: a class-agnostic
  torchvision Faster R-CNN;
- :mod:`thesislib.binpicking.detector_cache` -- The detector of notebook 03, trained once and kept;
- :mod:`thesislib.binpicking.label_stats` -- Statistics of a data set of simulated scenes, and
  re-thresholding of its labels;
- :mod:`thesislib.binpicking.objects` -- The objects dropped into the simulated bins;
- :mod:`thesislib.binpicking.pair_boxes` -- Boxes of object pairs and the crop of one box's map onto
  another box (thesis Sections 3.3-3.4);
- :mod:`thesislib.binpicking.picking` -- Does a predicted obstruction graph help a robot pick?
  Episodes in the physics simulator (notebook 09, beyond the thesis);
- :mod:`thesislib.binpicking.pipeline` -- Notebook 03's detector and relationship runs, as one
  function each, so that notebook 09 (the picking episodes) uses the very models notebook 03 trained
  and reports on, read from their caches;
- :mod:`thesislib.binpicking.plot` -- Figures of simulated scenes: graphs over images, overlaps,
  enlarged crops;
- :mod:`thesislib.binpicking.policies` -- The names of notebook 09's picking policies, without the
  simulator: the chapter object and the summaries read them without importing pybullet or torch;
- :mod:`thesislib.binpicking.relation_experiment` -- The pieces of notebook 03's experiment: models
  by name, the 2^3 ablation, training with curves, and the data as tensors (so the notebook holds
  calls and plots only);
- :mod:`thesislib.binpicking.relation_models` -- The two relationship-prediction modules of the
  thesis's Chapter 3, on a shared feature map;
- :mod:`thesislib.binpicking.relation_training` -- Training and evaluating the relationship modules
  on cached feature maps (notebook 03);
- :mod:`thesislib.binpicking.roi_align` -- RoI align with one sample per output cell, computed by
  ``grid_sample``, for training on the CPU;
- :mod:`thesislib.binpicking.scenes` -- Simulated cluttered scenes with directed obstruction labels
  (thesis Section 3.2);
- :mod:`thesislib.binpicking.sources` -- Where notebook 03's scenes come from: our simulated bins,
  VMRD, or a COCO-style file;
- :mod:`thesislib.binpicking.summaries` -- The closing summary of notebook 09, computed from its
  metrics alone, worded from the verdicts (:func:`thesislib.claims.in_words`): no line ranks
  policies or models by their means; ``tests/test_summaries.py`` feeds it inconclusive comparisons.
"""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "BinSceneDataset": ".dataset", "generate_dataset": ".dataset", "FAMILIES": ".scenes", "Scene": ".scenes",
    "SceneConfig": ".scenes", "simulate_scene": ".scenes"
}
__all__ = ["BinSceneDataset", "generate_dataset", "FAMILIES", "Scene", "SceneConfig", "simulate_scene"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
