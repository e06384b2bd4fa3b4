"""The relationship modules of Chapter 3 (notebook 03, thesis Sections 3.3-3.5): the edge boxes,
the VMRN-like baseline and the graph network, their training and scoring, and the ablation's
pieces.

Its modules:

- :mod:`thesislib.binpicking.relations.experiment` -- The pieces of notebook 03's experiment: models
  by name, the 2^3 ablation, training with curves, and the data as tensors (so the notebook holds
  calls and plots only);
- :mod:`thesislib.binpicking.relations.models` -- The two relationship-prediction modules of the
  thesis's Chapter 3, on a shared feature map;
- :mod:`thesislib.binpicking.relations.pair_boxes` -- Boxes of object pairs and the crop of one
  box's map onto another box (thesis Sections 3.3-3.4);
- :mod:`thesislib.binpicking.relations.training` -- Training and evaluating the relationship modules
  on cached feature maps (notebook 03).
"""
