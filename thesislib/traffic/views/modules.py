"""Distance modules whose pixel branch sees the frame as a plane, as turned pinhole views or as a
sphere (notebook 07), under cameras whose pose changes from frame to frame.

The structure is the thesis's D_d (Section 4.5): a box branch and a pixel branch per vehicle, shared
by both vehicles, and a head that returns both 3D positions and the distance. Only two things vary:

- what the pixel branch sees (:data:`thesislib.traffic.views.sampling.VIEWS`): ``planar`` crops through a
  small CNN, ``normalised`` turned views through the same CNN, ``spherical`` views of the sphere
  about the box's ray through ``S2Conv`` → ``SO3Conv`` → a readout near the identity rotation
  (:mod:`thesislib.spherical`), or ``none``: zero pixel features, D_d^no-pixel's analogue (the
  ``rays_only`` control, which shows what the box branch alone gets from the rays and the pose);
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

from ...arguments import integer, number_list
from ...spherical.layers import S2Conv, SO3Conv
from ...spherical.transforms import so3_integrate
from ..distance import DistanceModule
from .sampling import (SPHERICAL_MAPS, TAPS, VIEWS, box_rays, box_views, cached_pyramids, cap_directions, direction_pixels,
                       sample_cells)

BOX_INPUTS = ("pixels", "rays")
READOUTS = ("identity", "roll", "integral")
# notebook 07's arms: (view, box input) by name; "none" is no pixel branch (zero pixel features)
ARMS = {"rays_only": ("none", "rays"), "planar": ("planar", "rays"), "normalised": ("normalised", "rays"),
        "spherical": ("spherical", "rays"), "planar_pixel_coords": ("planar", "pixels"),
        "whole_frame": ("whole_frame", "rays"), "whole_frame_planar": ("whole_frame_planar", "rays")}
WHOLE_FRAME_VIEWS = ("whole_frame", "whole_frame_planar")  # the frame seen once, each box pooled from it
PLANAR_CHANNELS = (8, 16, 24)
SPHERICAL_CHANNELS = (12, 18)


def planar_branch(width: int, channels=PLANAR_CHANNELS) -> nn.Sequential:
    """Three 3x3 convolutions (the last two with stride 2), mean pooling, one linear layer."""
    c1, c2, c3 = channels
    return nn.Sequential(nn.Conv2d(3, c1, 3, padding=1), nn.ReLU(), nn.Conv2d(c1, c2, 3, stride=2, padding=1), nn.ReLU(),
                         nn.Conv2d(c2, c3, 3, stride=2, padding=1), nn.ReLU(), nn.AdaptiveAvgPool2d(1), nn.Flatten(),
                         nn.Linear(c3, width), nn.ReLU())


def so3_readout(x: torch.Tensor, readout: str = "identity") -> torch.Tensor:
    """Features ``(..., C)`` of SO(3) signals ``(..., C, 2b, 2b, 2b)`` (beta, alpha, gamma):
    ``identity``, the mean over the grid's rotations nearest the identity (the first polar angle,
    ``gamma = -alpha``: tilts by beta_0 without a turn about the ray, so the view's up is kept);
    ``roll``, the mean over every alpha and gamma at that polar angle (invariant to the turn about the
    ray, and averaging the tilts by beta_0 in every direction too: more than the roll alone);
    ``integral``, the mean over the whole group (invariant to every rotation)."""
    if readout not in READOUTS:
        raise ValueError(f"readout must be one of {', '.join(READOUTS)}; got {readout!r}")
    if readout == "integral":
        return so3_integrate(x)
    first = x[..., 0, :, :]  # (..., C, alpha, gamma) at beta_0
    if readout == "roll":
        return first.mean((-1, -2))
    n = first.shape[-1]
    k = torch.arange(n, device=x.device)
    return first[..., k, (-k) % n].mean(-1)


class SphericalBranch(nn.Module):
    """S² signals ``(K, 3, 2b, 2b)`` → ``S2Conv`` (bandwidth b → b/2) → ``SO3Conv`` (b/2 → b/4) →
    :func:`so3_readout` → a linear layer."""

    def __init__(self, width: int, b: int, channels=SPHERICAL_CHANNELS, readout: str = "identity"):
        super().__init__()
        if b % 4 or b < 4:
            raise ValueError(f"b must be a multiple of 4 of at least 4 (crop_size a multiple of 8), got {b!r}")
        if readout not in READOUTS:
            raise ValueError(f"readout must be one of {', '.join(READOUTS)}; got {readout!r}")
        c1, c2 = channels
        self.readout = readout
        self.s2 = S2Conv(3, c1, b, b // 2)
        self.so3 = SO3Conv(c1, c2, b // 2, b // 4)
        self.out = nn.Sequential(nn.Linear(c2, width), nn.ReLU())

    def forward(self, x):
        x = torch.relu(self.so3(torch.relu(self.s2(x))))
        return self.out(so3_readout(x, self.readout))


class WholeFrameSpherical(nn.Module):
    """The whole frame on the sphere, no per-box canonicalisation: the directions about the camera's
    optical axis on the isometric grid of bandwidth ``b`` (the camera's own frame: forward, right,
    up), sampled from the rectilinear frame through the lens model (zeros where the lens sees
    nothing), ``S2Conv`` (b → b/2) → ``SO3Conv`` (b/2 → b/2) once per frame; each box then takes the
    mean of the SO(3) features over the rotations whose pole lies within its angular radius of its
    centre ray (every turn about it; at least the nearest pole), and a linear layer."""

    def __init__(self, width: int, b: int, channels=SPHERICAL_CHANNELS, margin: float = 1.25):
        super().__init__()
        if b % 2 or b < 4:
            raise ValueError(f"b must be an even integer of at least 4 (crop_size), got {b!r}")
        c1, c2 = channels
        self.b, self.margin = b, margin
        self.s2 = S2Conv(3, c1, b, b // 2)
        self.so3 = SO3Conv(c1, c2, b // 2, b // 2)
        self.out = nn.Sequential(nn.Linear(c2, width), nn.ReLU())

    def sphere(self, images, cameras, pyramids=None) -> torch.Tensor:
        """Each frame on the grid: ``(F, 3, 2b, 2b)``."""
        frames = np.stack([c.rotation for c in cameras])
        pixels = direction_pixels(cameras, cap_directions(frames, self.b, TAPS))
        return sample_cells(images, np.arange(len(cameras)), pixels, TAPS, pyramids, device=self.s2.weight.device)

    def pooling(self, image_index, boxes, cameras) -> torch.Tensor:
        """Weights ``(K, 2b', 2b')`` of each box over the output grid's poles (``b' = b / 2``), rows summing to 1."""
        from .sampling import view_frames

        n = self.b // 2
        index = np.asarray(image_index, dtype=np.int64)
        b = np.asarray(boxes, dtype=float).reshape(-1, 4)
        weights = np.zeros((len(b), 2 * n, 2 * n))
        for i in np.unique(index):
            rows = np.flatnonzero(index == i)
            poles = cap_directions(cameras[i].rotation[None], n)[0]  # (2n, 2n, 3) in the world
            frames, radius = view_frames(cameras[i], b[rows], self.margin)
            angles = np.arccos(np.clip(np.einsum("hwj,kj->khw", poles, frames[:, 0]), -1, 1))
            inside = angles <= radius[:, None, None]
            nearest = angles.reshape(len(rows), -1).argmin(1)
            inside.reshape(len(rows), -1)[np.arange(len(rows)), nearest] = True
            weights[rows] = inside / inside.sum((1, 2), keepdims=True)
        return torch.as_tensor(weights, dtype=torch.float32)

    def forward(self, images, image_index, boxes, cameras, pyramids=None):
        sphere = self.sphere(images, cameras, pyramids) - 0.5
        x = torch.relu(self.so3(torch.relu(self.s2(sphere))))  # (F, C, 2n, 2n, 2n)
        index = torch.as_tensor(np.asarray(image_index, dtype=np.int64), device=x.device)
        weights = self.pooling(image_index, boxes.detach().cpu().numpy(), cameras).to(x.device, x.dtype)
        pooled = torch.einsum("kcjag,kja->kc", x[index], weights) / x.shape[-1]  # every turn about the ray
        return self.out(pooled)


class WholeFramePlanar(nn.Module):
    """The planar comparator of :class:`WholeFrameSpherical`: the whole rectilinear frame at half
    resolution through the planar branch's three convolutions (strides 1, 2, 2: a map at 1/8 of the
    frame), then each box, enlarged by ``margin``, pooled from that map by ``roi_align`` (2 x 2,
    averaged), and the same linear layer; its parameters are the planar branch's."""

    def __init__(self, width: int, channels=PLANAR_CHANNELS, margin: float = 1.25):
        super().__init__()
        c1, c2, c3 = channels
        self.margin = margin
        self.convs = nn.Sequential(nn.Conv2d(3, c1, 3, padding=1), nn.ReLU(), nn.Conv2d(c1, c2, 3, stride=2, padding=1),
                                   nn.ReLU(), nn.Conv2d(c2, c3, 3, stride=2, padding=1), nn.ReLU())
        self.out = nn.Sequential(nn.Linear(c3, width), nn.ReLU())

    def forward(self, images, image_index, boxes, cameras, pyramids=None):
        from torchvision.ops import roi_align

        features = self.convs(torch.nn.functional.avg_pool2d(images, 2) - 0.5)  # (F, C, H / 8, W / 8)
        centre, half = (boxes[:, :2] + boxes[:, 2:]) / 2, (boxes[:, 2:] - boxes[:, :2]) / 2 * self.margin
        index = torch.as_tensor(np.asarray(image_index), dtype=boxes.dtype, device=boxes.device).reshape(-1, 1)
        rois = torch.cat([index, centre - half, centre + half], dim=1).detach()
        pooled = roi_align(features, rois, output_size=(2, 2), spatial_scale=1 / 8, sampling_ratio=2, aligned=True)
        return self.out(pooled.mean((-1, -2)))


class ViewDistanceModule(DistanceModule):
    """D_d with pixel branch ``view`` and box input ``box_input``; ``forward(images, image_index,
    boxes, pairs, cameras, pyramids=None)`` as :class:`~thesislib.traffic.distance.DistanceModule`'s,
    with ``cameras[i]`` the camera of ``images[i]`` and ``pyramids[i]`` its cached pyramid
    (:meth:`frame_inputs`; given them, ``images`` may be ``None``, as in training and evaluation)."""

    def __init__(self, view: str, box_input: str = "rays", image_size=(640, 360), crop_size: int = 16,
                 width: int = 32, margin: float = 1.25, spherical_map: str = "isometric", readout: str = "identity"):
        known = VIEWS + ("none",) + WHOLE_FRAME_VIEWS
        if view not in known:
            raise ValueError(f"view must be one of {', '.join(known)}; got {view!r}")
        if spherical_map not in SPHERICAL_MAPS:
            raise ValueError(f"spherical_map must be one of {', '.join(SPHERICAL_MAPS)}; got {spherical_map!r}")
        if box_input not in BOX_INPUTS:
            raise ValueError(f"box_input must be one of {', '.join(BOX_INPUTS)}; got {box_input!r}")
        integer("crop_size", crop_size, low=8, high=64)
        integer("width", width, low=4, high=1024)
        if view == "spherical" and crop_size % 8:
            raise ValueError(f"crop_size must be a multiple of 8 for the spherical view, got {crop_size}")
        make_branch = {"spherical": lambda: SphericalBranch(width, crop_size // 2, readout=readout),
                       "whole_frame": lambda: WholeFrameSpherical(width, crop_size, margin=margin),
                       "whole_frame_planar": lambda: WholeFramePlanar(width, margin=margin)}.get(
            view, lambda: planar_branch(width))
        # the parent's layers and head, this view's pixel branch (unused by "none", as D_d^no-pixel's)
        super().__init__(view != "none", image_size, crop_size, width, box_inputs=4 if box_input == "pixels" else 18,
                         pixel_branch=make_branch)
        self.view, self.box_input, self.margin, self.spherical_map = view, box_input, margin, spherical_map

    @property
    def image_batch(self) -> bool:
        """Only the whole-frame planar comparator reads the frames as one batch; every other view
        samples each frame's cached pyramid (:meth:`frame_inputs`)."""
        return self.view == "whole_frame_planar"

    def frame_inputs(self, data, frames) -> dict:
        """Each frame's camera and, for the views that sample the frame through its pyramid, each
        frame's pyramid (:func:`~thesislib.traffic.views.sampling.cached_pyramids`: computed once per frame)."""
        if getattr(data, "cameras", None) is None:
            raise ValueError("these pairs carry no cameras: ViewDistanceModule needs a data set with poses")
        inputs = {"cameras": [data.cameras[f] for f in np.asarray(frames)]}
        if self.use_pixels and not self.image_batch:
            inputs["pyramids"] = cached_pyramids(data, frames)
        return inputs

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

    def branch(self, images, image_index, boxes, cameras, pyramids=None):
        features = self.d_bbox(self.box_features(image_index, boxes, cameras))
        if not self.use_pixels:
            return torch.cat([features, features.new_zeros(len(boxes), self.width)], dim=1)
        if self.view in WHOLE_FRAME_VIEWS:  # the frame once, each box pooled from it
            return torch.cat([features, self.d_pixels(images, image_index, boxes, cameras, pyramids)], dim=1)
        views = box_views(self.view, images, image_index, boxes, cameras, size=self.crop_size, margin=self.margin,
                          spherical_map=self.spherical_map, pyramids=pyramids, device=boxes.device)
        return torch.cat([features, self.d_pixels(views - 0.5)], dim=1)


def pixel_branch_parameters(model: ViewDistanceModule) -> int:
    """Trainable parameters of the pixel branch alone (0 for the ``none`` view, which uses none)."""
    return sum(p.numel() for p in model.d_pixels.parameters() if p.requires_grad) if model.use_pixels else 0


def arm_module(arm: str, params: dict, image_size, device: str = "cpu") -> ViewDistanceModule:
    """A fresh :class:`ViewDistanceModule` of ``arm`` (its view and box input: :data:`ARMS`) as
    notebook 07 builds every arm: the ``crop_size``, ``margin``, ``spherical_map`` and
    ``spherical_readout`` of ``params``, for frames of ``image_size`` (width, height), on ``device``."""
    view, box_input = ARMS[arm]
    return ViewDistanceModule(view, box_input, image_size=image_size, crop_size=params["crop_size"],
                              margin=params["margin"], spherical_map=params["spherical_map"],
                              readout=params["spherical_readout"]).to(device)


def view_run(spec: dict) -> dict:
    """One run of notebook 07, as a job of :mod:`thesislib.jobs`: a fresh :class:`ViewDistanceModule`
    of ``spec["view"]`` and ``spec["box_input"]`` (``crop_size``, ``margin``, ``spherical_map``,
    ``readout``), its outputs fitted to its training frames, trained by
    :func:`thesislib.traffic.distance.train` with the :class:`~thesislib.traffic.distance.TrainConfig`
    fields ``spec["config"]`` and ``spec["seed"]`` on the frames ``spec["train_frames"]`` of the pool
    ``spec["train"]``, its best epoch chosen on the frames ``spec["validation_frames"]`` of the pool
    ``spec["validation"]`` (each ``[folder, n_frames]`` of
    :func:`~thesislib.traffic.sim.frames.generate_dataset`, relative to the repository root or
    absolute), on ``spec["device"]``, chosen where the job runs. Returns the module's ``state`` and
    its training ``history``."""
    from ...reproducibility import choose_device
    from ...results import repo_root
    from ..dataset import VehiclePairs
    from ..distance import TrainConfig, train

    pool, val_pool = (VehiclePairs(repo_root() / spec[k][0], n_frames=spec[k][1]) for k in ("train", "validation"))
    train_data, val_data = pool.subset(spec["train_frames"]), val_pool.subset(spec["validation_frames"])
    torch.manual_seed(spec["seed"])
    model = ViewDistanceModule(spec["view"], spec["box_input"], image_size=train_data.image_size,
                               crop_size=spec["crop_size"], margin=spec["margin"], spherical_map=spec["spherical_map"],
                               readout=spec["readout"]).to(choose_device(spec["device"]))
    model.fit_targets(train_data)
    history = train(model, train_data, val_data, TrainConfig(**spec["config"]), seed=spec["seed"])
    return {"state": model.state_dict(), "history": history}


def view_datasets(params: dict) -> dict:
    """Notebook 07's data sets: ``{name: (pose set, frames, data seed)}``. The two training pools
    (seen poses; all pose bands) share their scenes (seed ``4 * seed``) and differ in their cameras,
    as do the two validation pools (``4 * seed + 1``) and the test sets (``4 * seed + 2``: the same
    scenes from seen, unseen, extrapolated, steeper and taller poses; the last two are the seen
    cameras with only the pitch or only the height extrapolated, :data:`~..sim.poses.SHIFTED`)."""
    base = 4 * params["seed"]
    val = params["val_pool_frames"]
    return {"pool_seen": ("seen", params["pool_frames"], base), "pool_all": ("all", params["pool_frames"], base),
            "val_seen": ("seen", val, base + 1), "val_all": ("all", val, base + 1),
            **{f"test_{t}": (t, params["n_test_frames"], base + 2) for t in TEST_POSE_SETS}}


TEST_POSE_SETS = ("seen", "unseen", "extrapolated", "steeper", "taller")  # every error is reported on each


# the arms every run trains (the primary comparison's and its control) and the arms of fewer runs
PRIMARY_ARMS = ("rays_only", "planar", "spherical")
SECONDARY_ARMS = ("normalised", "planar_pixel_coords")
WHOLE_FRAME_ARMS = ("whole_frame", "whole_frame_planar")  # exploratory at book: whole_frame_runs runs (one)
PILOT_SEED = 1000  # the learning rates are chosen on a run of seed + PILOT_SEED, never one of the reported runs


def learning_rates(text: str) -> tuple[float, ...]:
    """The grid ``"2e-3,4e-3"`` of ``lr_grid`` as floats (:func:`thesislib.arguments.number_list`)."""
    return number_list("lr_grid", text, 0.0, 1.0)


def view_config(params: dict, lr: float, epochs: int | None = None):
    """Notebook 07's schedule, the same for every arm but its learning rate: at most ``epochs``
    epochs (``params["epochs"]`` unless given) of batches of 4 frames, one cosine period, early
    stopping after ``patience`` epochs without a lower validation error, the box noise ``k_noise``
    (validation noise from ``seed``)."""
    from ..distance import TrainConfig

    epochs = params["epochs"] if epochs is None else epochs
    return TrainConfig(epochs=epochs, frames_per_batch=4, lr=float(lr), k_noise=params["k_noise"],
                       restart_epochs=epochs, eval_seed=params["seed"], patience=params["patience"])


def training_frames(params: dict, run_seed: int, pool_frames: int, part: str = "train") -> list[int]:
    """The ``n_train_frames`` (``part="train"``) or ``n_val_frames`` (``"validation"``) frames that
    the run of seed ``run_seed`` draws from a pool of ``pool_frames`` (the same for every arm of that
    run, and for its all-poses reference in its own pool), sorted."""
    n, tag = (params["n_train_frames"], 11) if part == "train" else (params["n_val_frames"], 13)
    rng = np.random.default_rng([int(run_seed), tag])
    return sorted(int(f) for f in rng.choice(pool_frames, size=n, replace=False))


def _spec(params: dict, arm: str, seed: int, lr: float, train: tuple, validation: tuple, epochs=None) -> dict:
    from dataclasses import asdict

    from ...jobs import relative

    view, box_input = ARMS[arm]
    return {"view": view, "box_input": box_input, "seed": int(seed), "train": [relative(train[0]), int(train[1])],
            "train_frames": training_frames(params, seed, int(train[1])),
            "validation": [relative(validation[0]), int(validation[1])],
            "validation_frames": training_frames(params, seed, int(validation[1]), "validation"),
            "config": asdict(view_config(params, lr, epochs)), "crop_size": params["crop_size"], "margin": params["margin"],
            "spherical_map": params["spherical_map"], "readout": params["spherical_readout"],
            "device": params["device"]}


def trained_arms(params: dict) -> tuple[str, ...]:
    """The arms this run of notebook 07 trains (the whole-frame ones only with ``whole_frame_runs``)."""
    return PRIMARY_ARMS + SECONDARY_ARMS + (WHOLE_FRAME_ARMS if params["whole_frame_runs"] else ())


def pilot_runs(params: dict, arms, pools: dict, validation: dict) -> list:
    """The learning-rate pilot: every arm of ``arms`` at every rate of ``lr_grid``, on the seen pool
    with seeds ``seed + PILOT_SEED + i`` for ``i < pilot_seeds``, for ``pilot_epochs`` epochs (none
    when the grid has one rate)."""
    from ...jobs import Job

    grid = learning_rates(params["lr_grid"])
    if len(grid) == 1:
        return []
    return [Job(view_run, _spec(params, arm, params["seed"] + PILOT_SEED + i, lr, pools["seen"], validation["seen"],
                                params["pilot_epochs"]))
            for arm in arms for lr in grid for i in range(params["pilot_seeds"])]


def chosen_rates(params: dict, arms, pilots: list, results: list) -> dict:
    """Each arm's learning rate: the grid's one, or the pilot's with the lowest best validation error,
    averaged over the pilot's seeds (ties to the smaller rate); with the pilot's mean errors:
    ``{arm: {"lr", "val_mae_m": {lr: error}}}``."""
    grid = learning_rates(params["lr_grid"])
    if len(grid) == 1:
        return {arm: {"lr": grid[0], "val_mae_m": {}} for arm in arms}
    chosen = {}
    for arm in arms:
        by_rate = {}
        for job, r in zip(pilots, results):
            if (job.spec["view"], job.spec["box_input"]) == ARMS[arm]:
                by_rate.setdefault(job.spec["config"]["lr"], []).append(r["history"]["best_val_mae_m"])
        errors = {lr: float(np.mean(v)) for lr, v in by_rate.items()}
        chosen[arm] = {"lr": min(sorted(errors), key=lambda lr: errors[lr]), "val_mae_m": errors}
    return chosen


def planned_view_runs(params: dict, rates: dict, pools: dict, validation: dict) -> list:
    """Notebook 07's runs as jobs, with the labels ``(arm, poses trained on, run)``: for each run k
    (seed ``seed + k``), every arm of :data:`PRIMARY_ARMS` on the seen pool, the reference arms
    (``reference_arms``) on the all-poses pool, for the first ``secondary_runs`` runs the arms of
    :data:`SECONDARY_ARMS` and for the first ``whole_frame_runs`` those of :data:`WHOLE_FRAME_ARMS`
    (a reference arm runs on all poses only where it also runs on seen ones); ``pools`` and ``validation`` map ``"seen"`` and ``"all"`` to ``(folder, n_frames)``, ``rates``
    each arm to its learning rate."""
    from ...jobs import Job

    reference = [a for a in params["reference_arms"].split(",") if a]
    planned = []
    for k in range(params["runs"]):
        seed = params["seed"] + k
        seen = list(PRIMARY_ARMS) + (list(SECONDARY_ARMS) if k < params["secondary_runs"] else []) + \
            (list(WHOLE_FRAME_ARMS) if k < params["whole_frame_runs"] else [])
        # a reference run only where its arm has a seen run to pair with (a gap needs both)
        todo = [(a, "seen") for a in seen] + [(a, "all") for a in reference if a in seen]
        for arm, poses in todo:
            job = Job(view_run, _spec(params, arm, seed, rates[arm], pools[poses], validation[poses]))
            planned.append(((arm, poses, k), job))
    return planned


def run_work(spec: dict) -> float:
    """A :func:`view_run`'s work in frame-epochs, for ``make plan-full``'s estimates."""
    frames = len(spec["train_frames"]) if "train_frames" in spec else spec["train"][1]  # older specs: the whole set
    return float(spec["config"]["epochs"] * frames)
