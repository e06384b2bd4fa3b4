"""The relationship modules of Chapter 3 (notebook 03, thesis Sections 3.3-3.5): the edge boxes,
the VMRN-like baseline and the graph network, their training and scoring, and the ablation's
pieces.

Its modules:

- :mod:`thesislib.binpicking.relations.ablation` -- The 2^3 ablation of the graph network: its
  variants, their names and the main effects of its three factors;
- :mod:`thesislib.binpicking.relations.arms` -- Notebook 03's arms, declared once (``ARMS``), and the
  models by kind (``make_model``);
- :mod:`thesislib.binpicking.relations.evaluation` -- Trained modules run on scenes: error types, both
  metrics, difficulty tags, the lift label, prediction times;
- :mod:`thesislib.binpicking.relations.experiment` -- Deprecated alias of ``arms``, ``ablation`` and
  ``protocol``, for one release;
- :mod:`thesislib.binpicking.relations.gap` -- Where the GN's F1 goes between ground-truth boxes and
  the detector's;
- :mod:`thesislib.binpicking.relations.models` -- The two relationship-prediction modules of the
  thesis's Chapter 3, on a shared feature map;
- :mod:`thesislib.binpicking.relations.pair_boxes` -- Boxes of object pairs and the crop of one
  box's map onto another box (thesis Sections 3.3-3.4);
- :mod:`thesislib.binpicking.relations.protocol` -- Train on the training scenes, choose on
  validation, score on test; the scenes as tensors;
- :mod:`thesislib.binpicking.relations.training` -- Training and evaluating the relationship modules
  on cached feature maps (notebook 03).
"""
