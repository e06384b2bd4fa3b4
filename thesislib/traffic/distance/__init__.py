"""The thesis's distance-estimation module D_d and its ablation D_d^no-pixel (Section 4.5, Figure 4.9).

One branch, shared by both vehicles, turns a vehicle's 2D box into features: ``d_bbox`` (fully
connected layers on the box's normalised coordinates) and ``d_pixels`` (ResNet basic blocks, from
torchvision, on the ``roi_align`` crop of the image at the box). ``d_head`` takes both vehicles'
features and returns the two 3D positions and the distance. D_d^no-pixel is the same module with
the pixel features replaced by zeros.

Training follows the thesis: box noise ``k_noise`` drawn afresh for every batch, a cosine learning
rate with warm restarts, and the box layers trained first without pixels (with larger batches):
:func:`train_with_pixels` starts from a trained no-pixel module and keeps its box layers frozen.
Batches are whole frames: every detected vehicle of a frame is cropped once (one noisy box per
vehicle, as a detector gives) and every pair of them is scored.

Its public names are those of its modules:

- :mod:`thesislib.traffic.distance.module` -- the network D_d (:class:`DistanceModule`), its
  parameter count, a module made from saved weights;
- :mod:`thesislib.traffic.distance.config` -- how one module is trained (:class:`TrainConfig`) and
  the thesis's two-stage schedule;
- :mod:`thesislib.traffic.distance.batches` -- whole frames as a batch, and a pair's errors;
- :mod:`thesislib.traffic.distance.evaluation` -- a module's errors per pair and per frame, under box
  noise of every level, and by off-axis angle;
- :mod:`thesislib.traffic.distance.training` -- the training loop and the thesis's three arms;
- :mod:`thesislib.traffic.distance.runs` -- notebook 06's training runs as jobs of
  :mod:`thesislib.jobs`;
- :mod:`thesislib.traffic.distance.report` -- what notebook 06 reports from its trained modules (not
  re-exported here: ``from thesislib.traffic.distance import report``).

The names here are the modules' own objects, bound once: a test that sets a module's setting (say
``RESUME_EVERY_S``) or replaces a function patches the module that reads it,
``thesislib.traffic.distance.training``, not this package.
"""

from .batches import frame_batch
from .config import BOX_KINDS, TARGETS, TrainConfig, thesis_schedule
from .evaluation import error_by_off_axis_angle, evaluate, frame_errors, noise_sweep, off_axis_angle_deg
from .module import DistanceModule, count_parameters, module_from_state
from .runs import RUN_ARMS, distance_run, planned_runs, run_work
from .training import RESUME_EVERY_S, train, train_control, train_no_pixel, train_with_pixels

__all__ = ["BOX_KINDS", "TARGETS", "RESUME_EVERY_S", "DistanceModule", "TrainConfig", "frame_batch", "evaluate",
           "train", "train_no_pixel", "train_with_pixels", "train_control", "thesis_schedule", "frame_errors",
           "off_axis_angle_deg", "count_parameters", "noise_sweep", "error_by_off_axis_angle", "RUN_ARMS",
           "module_from_state", "distance_run", "planned_runs", "run_work"]
