"""Distances between vehicles in wide-angle video (thesis Chapter 4): simulated intersections,
box noise, the distance modules, and the close calls of notebook 08. Its public names
(``simulate_frame``, ``generate_dataset``, ...) load on first use.

- :mod:`thesislib.traffic.chapters` -- The chapter objects of notebooks 06 (vehicle distances), 07
  (spherical distances) and 08 (close calls);
- :mod:`thesislib.traffic.close_calls` -- Notebook 08 (beyond the thesis): from boxes to close
  calls, their anticipation, where they are, and tracks of boxes across frames;
- :mod:`thesislib.traffic.dataset` -- The pairs of detected vehicles in simulated intersection
  frames (notebooks 06, 07 and 08);
- :mod:`thesislib.traffic.distance` -- The thesis's distance-estimation module D_d and its ablation
  D_d^no-pixel (Section 4.5, Figure 4.9): the module, its training, its evaluations, notebook 06's
  runs, and (:mod:`thesislib.traffic.distance.report`) what notebook 06 reports from its trained
  modules: the arms' test errors, their comparisons, the box-noise sweep's, and the two experiments
  beyond the thesis;
- :mod:`thesislib.traffic.distance_report` -- Deprecated alias of
  :mod:`thesislib.traffic.distance.report`;
- :mod:`thesislib.traffic.safety` -- Surrogate safety measures between vehicles on the ground plane
  (beyond the thesis, notebook 08);
- :mod:`thesislib.traffic.sim` -- The simulated intersection of Chapter 4 (thesis Sections 4.1-4.2,
  CARLA replaced by PyBullet): frames, boxes and their noise, the frames written in shards, cameras
  whose pose changes (notebook 07), the closest distance between vehicles, and the traffic over time
  (notebook 08);
- :mod:`thesislib.traffic.summaries` -- The closing summaries of notebooks 06, 07 and 08, computed
  from their metrics alone;
- :mod:`thesislib.traffic.views` -- Notebook 07 (beyond the thesis's Section 4.4): what a distance
  module's pixel branch sees of a box (planar, turned pinhole, spherical or whole-frame views), the
  modules that see them, and what the notebook reports.
"""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "corner_box": ".sim.boxes", "noisy_boxes": ".sim.boxes", "VehiclePairs": ".dataset", "crop_boxes": ".dataset",
    "generate_dataset": ".sim.frames", "VEHICLE_KINDS": ".sim.scene", "Frame": ".sim.scene",
    "intersection_camera": ".sim.scene", "simulate_frame": ".sim.scene", "simulate_sequence": ".sim.scene"
}
__all__ = ["corner_box", "noisy_boxes", "VehiclePairs", "crop_boxes", "generate_dataset", "VEHICLE_KINDS", "Frame",
           "intersection_camera", "simulate_frame", "simulate_sequence"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
