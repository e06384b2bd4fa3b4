"""Bin picking in clutter (thesis Chapter 3): simulated scenes, data sets, the detector and the
relationship models.

- :mod:`thesislib.binpicking.objects` -- the objects dropped into the scenes;
- :mod:`thesislib.binpicking.scenes` -- ``simulate_scene``, labels and difficulty tags;
- :mod:`thesislib.binpicking.dataset` -- ``generate_dataset`` and ``BinSceneDataset``;
- :mod:`thesislib.binpicking.detector` -- the Faster R-CNN detector and its average precision;
- :mod:`thesislib.binpicking.pair_boxes` -- union and intersection-with-margin boxes, the crop function;
- :mod:`thesislib.binpicking.relation_models` -- the VMRN-like baseline and the graph network;
- :mod:`thesislib.binpicking.relation_training` -- training on cached maps, predictions and scores;
- :mod:`thesislib.binpicking.relation_experiment` -- notebook 03's models, ablation and curves.
"""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "BinSceneDataset": ".dataset", "generate_dataset": ".dataset", "FAMILIES": ".scenes", "Scene": ".scenes",
    "SceneConfig": ".scenes", "simulate_scene": ".scenes"
}
__all__ = ["BinSceneDataset", "generate_dataset", "FAMILIES", "Scene", "SceneConfig", "simulate_scene"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
