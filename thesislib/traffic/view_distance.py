"""Distance modules whose pixel branch sees the frame as a plane, as turned pinhole views or as a
sphere (notebook 07), under cameras whose pose changes from frame to frame.

The structure is the thesis's D_d (Section 4.5): a box branch and a pixel branch per vehicle, shared
by both vehicles, and a head that returns both 3D positions and the distance. Only two things vary:

- what the pixel branch sees (:data:`thesislib.traffic.views.VIEWS`): ``planar`` crops through a
  small CNN, ``normalised`` turned views through the same CNN, or ``spherical`` caps through
  ``S2Conv`` → ``SO3Conv`` → the integral over SO(3) (:mod:`thesislib.spherical`);
- what the box branch sees: ``pixels``, the box's normalised pixel coordinates (notebook 06's
  input, which cannot know where the camera is), or ``rays``, the world directions of the box's
  centre and corners and the camera's position (the pose is recorded with each frame).

The channel widths are chosen so that the pixel branches have about the same number of parameters
(:func:`pixel_branch_parameters`; the tests hold them within 10 %). Training is
:func:`thesislib.traffic.distance.train`, unchanged: this module's :meth:`frame_inputs` hands each
batch its frames' cameras.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..checks import integer
from ..spherical.layers import S2Conv, SO3Conv
from ..spherical.transforms import so3_integrate
from .distance import DistanceModule
from .views import VIEWS, box_rays, box_views

BOX_INPUTS = ("pixels", "rays")
# notebook 07's arms: (view, box input) by name
ARMS = {"planar": ("planar", "rays"), "normalised": ("normalised", "rays"), "spherical": ("spherical", "rays"),
        "planar_pixel_coords": ("planar", "pixels")}
PLANAR_CHANNELS = (8, 16, 24)
SPHERICAL_CHANNELS = (12, 18)


def planar_branch(width: int, channels=PLANAR_CHANNELS) -> nn.Sequential:
    """Three 3x3 convolutions (the last two with stride 2), mean pooling, one linear layer."""
    c1, c2, c3 = channels
    return nn.Sequential(nn.Conv2d(3, c1, 3, padding=1), nn.ReLU(), nn.Conv2d(c1, c2, 3, stride=2, padding=1), nn.ReLU(),
                         nn.Conv2d(c2, c3, 3, stride=2, padding=1), nn.ReLU(), nn.AdaptiveAvgPool2d(1), nn.Flatten(),
                         nn.Linear(c3, width), nn.ReLU())


class SphericalBranch(nn.Module):
    """S² signals ``(K, 3, 2b, 2b)`` → ``S2Conv`` (bandwidth b → b/2) → ``SO3Conv`` (b/2 → b/4) →
    the integral over SO(3) (invariant to every rotation of the cap) → a linear layer."""

    def __init__(self, width: int, b: int, channels=SPHERICAL_CHANNELS):
        super().__init__()
        if b % 4 or b < 4:
            raise ValueError(f"b must be a multiple of 4 of at least 4 (crop_size a multiple of 8), got {b!r}")
        c1, c2 = channels
        self.s2 = S2Conv(3, c1, b, b // 2)
        self.so3 = SO3Conv(c1, c2, b // 2, b // 4)
        self.out = nn.Sequential(nn.Linear(c2, width), nn.ReLU())

    def forward(self, x):
        x = torch.relu(self.so3(torch.relu(self.s2(x))))
        return self.out(so3_integrate(x))


class ViewDistanceModule(DistanceModule):
    """D_d with pixel branch ``view`` and box input ``box_input``; ``forward(images, image_index,
    boxes, pairs, cameras)`` as :class:`~thesislib.traffic.distance.DistanceModule`'s, with
    ``cameras[i]`` the camera of ``images[i]``."""

    def __init__(self, view: str, box_input: str = "rays", image_size=(640, 360), crop_size: int = 16,
                 width: int = 32, margin: float = 1.25):
        if view not in VIEWS:
            raise ValueError(f"view must be one of {', '.join(VIEWS)}; got {view!r}")
        if box_input not in BOX_INPUTS:
            raise ValueError(f"box_input must be one of {', '.join(BOX_INPUTS)}; got {box_input!r}")
        integer("crop_size", crop_size, low=8, high=64)
        integer("width", width, low=4, high=1024)
        if view == "spherical" and crop_size % 8:
            raise ValueError(f"crop_size must be a multiple of 8 for the spherical view, got {crop_size}")
        make_branch = (lambda: SphericalBranch(width, crop_size // 2)) if view == "spherical" else \
            (lambda: planar_branch(width))
        super().__init__(True, image_size, crop_size, width, box_inputs=4 if box_input == "pixels" else 18,
                         pixel_branch=make_branch)  # the parent's layers and head, this view's pixel branch
        self.view, self.box_input, self.margin = view, box_input, margin

    def frame_inputs(self, data, frames) -> dict:
        if getattr(data, "cameras", None) is None:
            raise ValueError("these pairs carry no cameras: ViewDistanceModule needs a data set with poses")
        return {"cameras": [data.cameras[f] for f in np.asarray(frames)]}

    def box_features(self, image_index, boxes, cameras) -> torch.Tensor:
        if self.box_input == "pixels":
            return boxes / self.box_scale * 2 - 1
        index = np.asarray(torch.as_tensor(image_index).cpu(), dtype=np.int64)
        b = boxes.detach().cpu().numpy()
        rows = np.empty((len(b), 18), dtype=np.float32)
        for i in np.unique(index):
            k = np.flatnonzero(index == i)
            rows[k, :15] = box_rays(cameras[i], b[k]).reshape(len(k), 15)
            rows[k, 15:] = cameras[i].position / 10.0
        return torch.from_numpy(rows).to(boxes.device)

    def branch(self, images, image_index, boxes, cameras):
        features = self.d_bbox(self.box_features(image_index, boxes, cameras))
        views = box_views(self.view, images, image_index, boxes, cameras, size=self.crop_size, margin=self.margin)
        return torch.cat([features, self.d_pixels(views - 0.5)], dim=1)


def pixel_branch_parameters(model: ViewDistanceModule) -> int:
    """Trainable parameters of the pixel branch alone."""
    return sum(p.numel() for p in model.d_pixels.parameters() if p.requires_grad)


def view_run(spec: dict) -> dict:
    """One run of notebook 07, as a job of :mod:`thesislib.jobs`: a fresh :class:`ViewDistanceModule`
    of ``spec["view"]`` and ``spec["box_input"]`` (``crop_size``, ``margin``), its outputs fitted
    to the training frames, trained by :func:`thesislib.traffic.distance.train` with the
    :class:`~thesislib.traffic.distance.TrainConfig` fields ``spec["config"]`` and ``spec["seed"]``
    on the frames ``spec["train"]``, its best epoch chosen on ``spec["validation"]`` (``[folder,
    n_frames]`` of :func:`~thesislib.traffic.dataset.generate_dataset`, relative to the repository
    root or absolute), on ``spec["device"]``, chosen where the job runs. Returns the module's
    ``state`` and its training ``history``."""
    from ..reproducibility import choose_device
    from ..results import repo_root
    from .dataset import VehiclePairs
    from .distance import TrainConfig, train

    train_data, val_data = (VehiclePairs(repo_root() / spec[k][0], n_frames=spec[k][1]) for k in ("train", "validation"))
    torch.manual_seed(spec["seed"])
    model = ViewDistanceModule(spec["view"], spec["box_input"], image_size=train_data.image_size,
                               crop_size=spec["crop_size"], margin=spec["margin"]).to(choose_device(spec["device"]))
    model.fit_targets(train_data)
    history = train(model, train_data, val_data, TrainConfig(**spec["config"]), seed=spec["seed"])
    return {"state": model.state_dict(), "history": history}


def view_config(params: dict):
    """Notebook 07's schedule, the same for every arm: ``epochs`` epochs of batches of 4 frames at
    2e-3, one cosine period, the box noise ``k_noise`` (validation noise from ``seed``)."""
    from .distance import TrainConfig

    return TrainConfig(epochs=params["epochs"], frames_per_batch=4, lr=2e-3, k_noise=params["k_noise"],
                       restart_epochs=params["epochs"], eval_seed=params["seed"])


def planned_view_runs(params: dict, arms: dict, train: tuple, validation: tuple) -> list:
    """Notebook 07's runs as jobs: for each run k (seed ``seed + k``) every arm of ``arms``
    (``{name: (view, box_input)}``) in turn, on the frames ``train`` and ``validation``
    (``(folder, n_frames)``), on :func:`view_config`'s schedule."""
    from dataclasses import asdict

    from ..jobs import Job, relative

    config = view_config(params)

    spec = lambda arm, k: {"view": arms[arm][0], "box_input": arms[arm][1], "seed": params["seed"] + k,
                           "train": [relative(train[0]), int(train[1])],
                           "validation": [relative(validation[0]), int(validation[1])], "config": asdict(config),
                           "crop_size": params["crop_size"], "margin": params["margin"], "device": params["device"]}
    return [Job(view_run, spec(arm, k)) for k in range(params["runs"]) for arm in arms]


def run_work(spec: dict) -> float:
    """A :func:`view_run`'s work in frame-epochs, for ``make plan-full``'s estimates."""
    return float(spec["config"]["epochs"] * spec["train"][1])

