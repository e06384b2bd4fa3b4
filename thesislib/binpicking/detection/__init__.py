"""The object detector of Chapter 3 (notebook 03): the class-agnostic Faster R-CNN, its RoI
pooling for the CPU, and the detector trained once and kept.

Its modules:

- :mod:`thesislib.binpicking.detection.detector` -- The object detector ``D_V`` of Chapter 3: a
  class-agnostic torchvision Faster R-CNN;
- :mod:`thesislib.binpicking.detection.detector_cache` -- The detector of notebook 03, trained once
  and kept;
- :mod:`thesislib.binpicking.detection.roi_align` -- RoI align with one sample per output cell,
  computed by ``grid_sample``, for training on the CPU.
"""
