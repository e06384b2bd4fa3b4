"""Distances between vehicles in wide-angle video (thesis Chapter 4): simulated intersections,
box noise, the distance modules, and the close calls of notebook 08. Its public names
(``simulate_frame``, ``generate_dataset``, ...) load on first use.

- :mod:`thesislib.traffic.anticipation` -- Anticipating close calls on their onsets, and a learned
  predictor (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.boxes` -- 2D boxes of vehicles and the thesis's box-noise model (Section
  4.5);
- :mod:`thesislib.traffic.chapters` -- The chapter objects of notebooks 06 (vehicle distances), 07
  (spherical distances) and 08 (close calls);
- :mod:`thesislib.traffic.close_calls` -- From boxes to close calls: the pipeline of notebook 08
  (beyond the thesis);
- :mod:`thesislib.traffic.dataset` -- Data sets of simulated intersection frames and the pairs of
  detected vehicles in them;
- :mod:`thesislib.traffic.distance` -- The thesis's distance-estimation module D_d and its ablation
  D_d^no-pixel (Section 4.5, Figure 4.9);
- :mod:`thesislib.traffic.location` -- Where the close calls are, measured against a reference
  (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.movements` -- Traffic through the simulated crossing over time: turning
  movements, yielding and close calls (beyond the thesis, notebook 08);
- :mod:`thesislib.traffic.poses` -- Cameras whose pose changes from frame to frame (notebook 07), in
  pose sets that never overlap;
- :mod:`thesislib.traffic.safety` -- Surrogate safety measures between vehicles on the ground plane
  (beyond the thesis, notebook 08);
- :mod:`thesislib.traffic.scene` -- Simulated wide-angle intersections (thesis Sections 4.1-4.2,
  CARLA replaced by PyBullet);
- :mod:`thesislib.traffic.separation` -- The closest distance between two vehicles' oriented 3D
  boxes (beyond the thesis, Section 4.5);
- :mod:`thesislib.traffic.sequences` -- Sequences of the simulated crossing seen by the corner
  camera, with their close calls (beyond the thesis, notebook 08);
- :mod:`thesislib.traffic.summaries` -- The closing summaries of notebooks 06, 07 and 08, computed
  from their metrics alone;
- :mod:`thesislib.traffic.tracking` -- Tracks of boxes across frames (beyond the thesis, notebook
  08);
- :mod:`thesislib.traffic.view_distance` -- Distance modules whose pixel branch sees the frame as a
  plane, as turned pinhole views or as a sphere (notebook 07), under cameras whose pose changes from
  frame to frame;
- :mod:`thesislib.traffic.view_report` -- What notebook 07 reports from its runs: test errors per arm
  and pose set, the generalisation gaps, their comparisons and the convergence checks;
- :mod:`thesislib.traffic.views` -- What a distance module's pixel branch sees of a box (notebook
  07): resamplings of a frame.
"""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "corner_box": ".boxes", "noisy_boxes": ".boxes", "VehiclePairs": ".dataset", "crop_boxes": ".dataset",
    "generate_dataset": ".dataset", "VEHICLE_KINDS": ".scene", "Frame": ".scene",
    "intersection_camera": ".scene", "simulate_frame": ".scene", "simulate_sequence": ".scene"
}
__all__ = ["corner_box", "noisy_boxes", "VehiclePairs", "crop_boxes", "generate_dataset", "VEHICLE_KINDS", "Frame",
           "intersection_camera", "simulate_frame", "simulate_sequence"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
