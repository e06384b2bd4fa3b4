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
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
import torch
from torch import nn
from torchvision.models.resnet import BasicBlock

from ..arguments import integer, number
from ..training import random_state, resume_for, set_random_state
from .sim.boxes import noisy_boxes
from .dataset import VehiclePairs, crop_boxes

BOX_KINDS = ("corners", "mask")
TARGETS = ("centroid", "closest")

RESUME_EVERY_S = 300.0  # how often a job's training state is kept (thesislib.training.Resume)


def _pixel_branch(width: int) -> nn.Sequential:
    """A small ResNet (three of torchvision's basic blocks) from a crop to ``width`` features."""
    def down(cin, cout):
        return nn.Sequential(nn.Conv2d(cin, cout, 1, stride=2, bias=False), nn.BatchNorm2d(cout))

    return nn.Sequential(
        nn.Conv2d(3, 16, 3, padding=1, bias=False), nn.BatchNorm2d(16), nn.ReLU(inplace=True),
        BasicBlock(16, 16),
        BasicBlock(16, 32, stride=2, downsample=down(16, 32)),
        BasicBlock(32, width, stride=2, downsample=down(32, width)),
        nn.AdaptiveAvgPool2d(1), nn.Flatten())


class DistanceModule(nn.Module):
    """D_d (``use_pixels=True``) or D_d^no-pixel (``use_pixels=False``).

    ``forward(images, image_index, boxes, pairs)`` takes float images ``(F, 3, H, W)``, one box
    per vehicle ``(K, 4)`` in pixels with the index of its image ``(K,)``, and pairs ``(P, 2)`` of
    vehicle indices; it returns ``(p_a, p_b, d)``: positions ``(P, 3)`` in metres (world frame)
    and distances ``(P,)``. Both variants have the same parameters, so one's state loads into the
    other.
    """

    def __init__(self, use_pixels: bool = True, image_size=(640, 360), crop_size: int = 32, width: int = 64, *,
                 box_inputs: int = 4, pixel_branch: Callable[[], nn.Module] | None = None):
        """``box_inputs``: the box branch's input features per vehicle (4: the box's pixel
        coordinates); ``pixel_branch``: a function that makes the pixel branch (the thesis's small
        CNN by default), called after the box branch is made, so that a seed gives every variant
        its weights in the same order. A subclass (notebook 07's views) passes its own."""
        super().__init__()
        if not isinstance(crop_size, int) or not 8 <= crop_size <= 128:
            raise ValueError(f"crop_size must be an integer in [8, 128], got {crop_size!r}")
        if not isinstance(width, int) or not 4 <= width <= 1024:
            raise ValueError(f"width must be an integer in [4, 1024], got {width!r}")
        integer("box_inputs", box_inputs, low=1)
        self.use_pixels = bool(use_pixels)
        self.crop_size = crop_size
        self.width = width
        self.d_bbox = nn.Sequential(nn.Linear(box_inputs, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU(),
                                    nn.Linear(width, width), nn.ReLU())
        self.d_pixels = _pixel_branch(width) if pixel_branch is None else pixel_branch()
        self._add_head(width, image_size)

    def _add_head(self, width: int, image_size) -> None:
        """``d_head`` (both vehicles' features to two positions and a distance) and the buffers that
        scale its inputs and outputs."""
        self.d_head = nn.Sequential(nn.Linear(4 * width, 2 * width), nn.ReLU(), nn.Linear(2 * width, width), nn.ReLU(),
                                    nn.Linear(width, 7))
        w, h = image_size
        self.register_buffer("box_scale", torch.tensor([w, h, w, h], dtype=torch.float32))
        self.register_buffer("position_mean", torch.zeros(3))
        self.register_buffer("metres", torch.tensor(10.0))

    @property
    def image_batch(self) -> bool:
        """Whether ``forward`` reads the batch's frames as one tensor (D_d's crops do; a module that
        reads each frame from :meth:`frame_inputs` gets ``None`` instead, and no batch is copied)."""
        return self.use_pixels

    def frame_inputs(self, data: VehiclePairs, frames) -> dict:
        """What ``forward`` needs beyond the images and boxes of ``frames`` (nothing here; the
        modules of notebook 07 take each frame's camera)."""
        return {}

    def fit_targets(self, data: VehiclePairs) -> None:
        """Centre and scale the outputs on a training set's positions (stored in the state)."""
        centroids = torch.as_tensor(data.vehicles["centroid"], dtype=torch.float32)
        self.position_mean.copy_(centroids.mean(0))
        self.metres.copy_((centroids - centroids.mean(0)).norm(dim=1).mean().clamp(min=1.0))

    def branch(self, images, image_index, boxes):
        features = self.d_bbox(boxes / self.box_scale * 2 - 1)
        if self.use_pixels:
            crops = crop_boxes(images, image_index, boxes, size=self.crop_size)
            pixels = self.d_pixels(crops - 0.5)
        else:
            pixels = features.new_zeros(len(boxes), self.width)
        return torch.cat([features, pixels], dim=1)

    def forward(self, images, image_index, boxes, pairs, **inputs):
        """``inputs`` are :meth:`frame_inputs`' (none here), passed on to :meth:`branch`."""
        f = self.branch(images, image_index, boxes, **inputs)
        out = self.d_head(torch.cat([f[pairs[:, 0]], f[pairs[:, 1]]], dim=1))
        p_a = self.position_mean + self.metres * out[:, 0:3]
        p_b = self.position_mean + self.metres * out[:, 3:6]
        return p_a, p_b, self.metres * out[:, 6]


@dataclass(frozen=True)
class TrainConfig:
    """How one module is trained; invalid values raise ``ValueError`` naming the field."""

    epochs: int = 30
    frames_per_batch: int = 4
    lr: float = 1e-3
    weight_decay: float = 1e-4
    k_noise: float = 0.2
    restart_epochs: int = 10  # period of the cosine schedule's warm restarts
    box_kind: str = "corners"
    target: str = "centroid"
    same_offset: bool = False
    freeze_boxes: bool = False
    eval_seed: int = 0  # seeds the validation noise, the same every epoch (notebook 06: its own seed)
    patience: int = 0  # stop once this many epochs in a row have not lowered the validation error (0: never)

    def __post_init__(self):
        for name, low in (("epochs", 1), ("frames_per_batch", 1), ("restart_epochs", 1), ("eval_seed", 0),
                          ("patience", 0)):
            value = getattr(self, name)
            integer(name, value, low=low)
        for name in ("lr", "weight_decay", "k_noise"):
            value = getattr(self, name)
            number(name, value, low=0)
        if self.lr == 0:
            raise ValueError("lr must be positive, got 0")
        if self.box_kind not in BOX_KINDS:
            raise ValueError(f"box_kind must be one of {', '.join(BOX_KINDS)}; got {self.box_kind!r}")
        if self.target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {self.target!r}")


def frame_batch(data: VehiclePairs, frames, k_noise: float, rng: np.random.Generator, box_kind: str = "corners",
                target: str = "centroid", same_offset: bool = False, swap: bool = False, images: bool = True):
    """Inputs and targets for every pair of the frames ``frames``.

    Returns ``(images, image_index, boxes, pairs, targets)``; ``targets`` holds ``p_a``, ``p_b``,
    ``d`` and the rows ``pair_ids`` of ``data.pairs``. With ``swap`` each pair's order is drawn at
    random (the module should not care which vehicle is A). ``images=False`` leaves the images out
    (``None``) for a module that does not look at them.
    """
    frames = np.asarray(frames, dtype=np.int64)
    members = np.concatenate([data.frame_vehicles[f] for f in frames])
    local = np.full(len(data.vehicles["frame"]), -1, dtype=np.int64)
    local[members] = np.arange(len(members))
    where = np.full(data.n_frames, -1, dtype=np.int64)
    where[frames] = np.arange(len(frames))
    boxes = noisy_boxes(data.vehicles[f"box_{box_kind}"][members], k_noise, rng, same_offset=same_offset)
    pair_ids = np.concatenate([data.frame_pairs[f] for f in frames])
    pairs = data.pairs[pair_ids].copy()
    if swap and len(pairs):
        flip = rng.random(len(pairs)) < 0.5
        pairs[flip] = pairs[flip][:, ::-1]
    centroid = data.vehicles["centroid"]
    distance = data.closest_m if target == "closest" else data.distance_m
    targets = {"p_a": torch.as_tensor(centroid[pairs[:, 0]], dtype=torch.float32),
               "p_b": torch.as_tensor(centroid[pairs[:, 1]], dtype=torch.float32),
               "d": torch.as_tensor(distance[pair_ids], dtype=torch.float32), "pair_ids": pair_ids}
    return (data.float_images(frames) if images else None, torch.as_tensor(where[data.vehicles["frame"][members]]),
            torch.as_tensor(boxes, dtype=torch.float32), torch.as_tensor(local[pairs]), targets)


def _on(device, images, index, boxes, pairs, targets):
    """A :func:`frame_batch` moved to ``device`` (the model's)."""
    move = lambda t: None if t is None else t.to(device)
    return (move(images), move(index), move(boxes), move(pairs),
            {k: (v.to(device) if torch.is_tensor(v) else v) for k, v in targets.items()})


def _device(model: nn.Module) -> torch.device:
    return next(model.parameters()).device


def _errors(outputs, targets):
    p_a, p_b, d = outputs
    return (p_a - targets["p_a"]).norm(dim=1), (p_b - targets["p_b"]).norm(dim=1), (d - targets["d"]).abs()


@torch.no_grad()
def evaluate(model: DistanceModule, data: VehiclePairs, k_noise: float = 0.2, seed: int = 0,
             box_kind: str = "corners", target: str = "centroid", same_offset: bool = False,
             frames_per_batch: int = 16) -> dict:
    """Errors of ``model`` on every pair of ``data`` with box noise ``k_noise`` drawn from ``seed``
    (the same draws for every model evaluated with the same arguments).

    Returns per-pair arrays ``err_a``, ``err_b`` (position errors, metres), ``err_d`` (absolute
    distance error), ``d_hat``, the noisy ``boxes`` ``(P, 2, 4)``, ``pair_ids``, ``frame`` (the
    pair's frame), and their means ``mae_a``, ``mae_b``, ``mae_d``.
    """
    TrainConfig(k_noise=k_noise, box_kind=box_kind, target=target, eval_seed=seed)  # validates
    was_training = model.training
    model.eval()
    rng = np.random.default_rng(seed)
    parts = {"err_a": [], "err_b": [], "err_d": [], "d_hat": [], "boxes": [], "pair_ids": [], "frame": []}
    for start in range(0, data.n_frames, frames_per_batch):
        frames = np.arange(start, min(start + frames_per_batch, data.n_frames))
        images, index, boxes, pairs, targets = frame_batch(data, frames, k_noise, rng, box_kind, target, same_offset,
                                                           images=model.image_batch)
        if not len(pairs):
            continue
        parts["boxes"].append(boxes[pairs].numpy())
        images, index, boxes, pairs, targets = _on(_device(model), images, index, boxes, pairs, targets)
        outputs = model(images, index, boxes, pairs, **model.frame_inputs(data, frames))
        for name, value in zip(("err_a", "err_b", "err_d"), _errors(outputs, targets)):
            parts[name].append(value.cpu().numpy())
        parts["d_hat"].append(outputs[2].cpu().numpy())
        parts["pair_ids"].append(targets["pair_ids"])
        parts["frame"].append(data.vehicles["frame"][data.pairs[targets["pair_ids"], 0]])
    model.train(was_training)
    out = {name: np.concatenate(value) for name, value in parts.items()}
    out.update({f"mae_{k}": float(out[f"err_{k}"].mean()) for k in ("a", "b", "d")})
    return out


def train(model: DistanceModule, train_data: VehiclePairs, val_data: VehiclePairs, config: TrainConfig,
          seed: int = 0, progress=None) -> dict:
    """Train ``model`` in place; keep the weights of the epoch with the lowest validation distance
    error. Returns the history: per epoch the learning rate at its start and the training
    (running, with fresh noise) and validation (fixed noise) errors of A, B and the distance;
    ``best_epoch`` (1-based), ``best_val_mae_m``, ``total_epochs`` (the most it may run),
    ``epochs_run`` (fewer when ``config.patience`` stopped it early), ``seconds``, ``config``."""
    if not isinstance(config, TrainConfig):
        raise ValueError(f"config must be a TrainConfig, got {type(config).__name__}")
    torch.manual_seed(seed)
    rng = np.random.default_rng([seed, 1])
    # inside a job (thesislib.jobs), the state after each epoch is kept every few minutes, so that a
    # requeued job continues at its next epoch with the numbers of an uninterrupted run
    tag = hashlib.sha256(json.dumps([asdict(config), seed, model.use_pixels], sort_keys=True).encode()).hexdigest()[:8]
    resume = resume_for(f"distance-{tag}", RESUME_EVERY_S)
    if config.freeze_boxes:
        for p in model.d_bbox.parameters():
            p.requires_grad_(False)
    params = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.AdamW(params, lr=config.lr, weight_decay=config.weight_decay)
    n_batches = max(1, -(-train_data.n_frames // config.frames_per_batch))
    schedule = torch.optim.lr_scheduler.CosineAnnealingWarmRestarts(optimiser, T_0=config.restart_epochs * n_batches)
    keys = ("err_a", "err_b", "err_d")
    history = {"lr": [], "train": {k: [] for k in keys}, "val": {k: [] for k in keys}}
    best, best_state, start, first, before = math.inf, None, time.perf_counter(), 0, 0.0
    state = resume.load(_device(model)) if resume is not None else None
    if state is not None:
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        set_random_state(state["rng"])
        rng.bit_generator.state = state["numpy_rng"]
        history, best, best_state, first, before = (state["history"], state["best"], state["best_state"],
                                                    state["epoch"] + 1, state["seconds"])
    for epoch in range(first, config.epochs):
        model.train()
        history["lr"].append(optimiser.param_groups[0]["lr"])
        sums, count = np.zeros(3), 0
        order = rng.permutation(train_data.n_frames)
        for b in range(n_batches):
            frames = order[b * config.frames_per_batch:(b + 1) * config.frames_per_batch]
            images, index, boxes, pairs, targets = _on(_device(model), *frame_batch(
                train_data, frames, config.k_noise, rng, config.box_kind, config.target, config.same_offset, swap=True,
                images=model.image_batch))
            if len(pairs):
                errors = _errors(model(images, index, boxes, pairs, **model.frame_inputs(train_data, frames)), targets)
                loss = sum(e.mean() for e in errors)
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                sums += [e.detach().sum().item() for e in errors]
                count += len(pairs)
            schedule.step()
        for k, s in zip(keys, sums / max(count, 1)):
            history["train"][k].append(float(s))
        val = evaluate(model, val_data, config.k_noise, config.eval_seed, config.box_kind, config.target,
                       config.same_offset)
        for k in keys:
            history["val"][k].append(val[f"mae_{k[-1]}"])
        if val["mae_d"] < best:
            best, best_state = val["mae_d"], copy.deepcopy(model.state_dict())
            history["best_epoch"] = epoch + 1
        if config.patience and epoch + 1 - history["best_epoch"] >= config.patience:  # early stopping
            if progress is not None:
                progress.update(1)
            break
        if progress is not None:
            progress.update(1)
        if resume is not None and epoch < config.epochs - 1 and resume.due():
            resume.save({"epoch": epoch, "model": model.state_dict(), "optimiser": optimiser.state_dict(),
                         "schedule": schedule.state_dict(), "rng": random_state(), "numpy_rng": rng.bit_generator.state,
                         "history": history, "best": best, "best_state": best_state,
                         "seconds": before + time.perf_counter() - start}, _device(model))
    model.load_state_dict(best_state)
    for p in model.parameters():
        p.requires_grad_(True)
    history.update(best_val_mae_m=float(best), total_epochs=config.epochs, epochs_run=len(history["lr"]),
                   seconds=before + time.perf_counter() - start, config=asdict(config))
    return history


def train_no_pixel(train_data, val_data, config: TrainConfig, seed: int = 0, progress=None, device: str = "cpu",
                   **module_kwargs):
    """A fresh D_d^no-pixel, trained on ``device``: ``(model, history)``."""
    torch.manual_seed(seed)
    model = DistanceModule(use_pixels=False, image_size=train_data.image_size, **module_kwargs)
    model.fit_targets(train_data)
    model.to(device)
    return model, train(model, train_data, val_data, config, seed, progress)


def train_with_pixels(train_data, val_data, config: TrainConfig, boxes_from: DistanceModule, seed: int = 0,
                      progress=None):
    """D_d started from the trained no-pixel module ``boxes_from`` (its box layers, head and target
    scale; the pixel branch is fresh), trained with pixels: ``(model, history)``. With
    ``config.freeze_boxes`` the box layers stay as ``boxes_from`` trained them, as in the thesis."""
    if not isinstance(boxes_from, DistanceModule) or boxes_from.use_pixels:
        raise ValueError("boxes_from must be a trained no-pixel DistanceModule")
    torch.manual_seed(seed)
    model = DistanceModule(use_pixels=True, image_size=tuple(int(x) for x in boxes_from.box_scale[:2]),
                           crop_size=boxes_from.crop_size, width=boxes_from.width)
    fresh = {k: v for k, v in model.state_dict().items() if k.startswith("d_pixels.")}
    model.to(_device(boxes_from))  # on the device of the run it starts from
    model.load_state_dict({**boxes_from.state_dict(), **fresh})
    return model, train(model, train_data, val_data, config, seed, progress)


def train_control(train_data, val_data, config: TrainConfig, boxes_from: DistanceModule, seed: int = 0,
                  progress=None):
    """The control arm of :func:`train_with_pixels`: a copy of the trained no-pixel module
    ``boxes_from`` given the same second stage (``config``: its epochs, batches, learning rate and
    frozen box layers) without pixels, so that only its head trains on. D_d against this arm
    measures what the pixels add, not what more training adds: ``(model, history)``."""
    if not isinstance(boxes_from, DistanceModule) or boxes_from.use_pixels:
        raise ValueError("boxes_from must be a trained no-pixel DistanceModule")
    torch.manual_seed(seed)
    model = copy.deepcopy(boxes_from)
    return model, train(model, train_data, val_data, config, seed, progress)


def thesis_schedule(epochs_no_pixel: int, epochs_pixels: int, cosine_periods: int, k_noise: float,
                    same_offset: bool, eval_seed: int) -> tuple[TrainConfig, TrainConfig]:
    """The two stages of the thesis's schedule: D_d^no-pixel (batches of 8 frames, learning rate
    3e-3) and the second stage of D_d and of its control arm (batches of 4 frames, 1e-3, box
    layers frozen), each with ``cosine_periods`` warm restarts. ``eval_seed`` (the notebook's seed)
    draws the validation noise, the same for every run and epoch of one notebook run."""
    common = dict(k_noise=k_noise, same_offset=same_offset, eval_seed=eval_seed)
    first = TrainConfig(epochs=epochs_no_pixel, frames_per_batch=8, lr=3e-3,
                        restart_epochs=max(1, epochs_no_pixel // cosine_periods), **common)
    second = TrainConfig(epochs=epochs_pixels, frames_per_batch=4, lr=1e-3,
                         restart_epochs=max(1, epochs_pixels // cosine_periods), freeze_boxes=True, **common)
    return first, second


def frame_errors(result: dict, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame mean distance error of an :func:`evaluate` result and the frame's number of pairs,
    over the frames that hold a pair (the same frames for every model evaluated on one data set):
    the items, and their weights, of :func:`thesislib.stats.compare`."""
    counts = np.bincount(result["frame"], minlength=n_frames)
    sums = np.bincount(result["frame"], weights=result["err_d"], minlength=n_frames)
    keep = counts > 0
    return sums[keep] / counts[keep], counts[keep]


def off_axis_angle_deg(camera, boxes) -> np.ndarray:
    """Angle in degrees between the camera's optical axis and the ray through each box's centre
    (``boxes`` ``(..., 4)``): 0 at the image centre, about 75 at its left and right edges."""
    boxes = np.asarray(boxes, float)
    u, v = (boxes[..., 0] + boxes[..., 2]) / 2, (boxes[..., 1] + boxes[..., 3]) / 2
    cu, cv = camera.centre
    return np.degrees(np.arctan(np.hypot(u - cu, v - cv) / camera.focal_px))


def count_parameters(model: nn.Module, used_only: bool = True) -> int:
    """Trainable parameters; for D_d^no-pixel, ``used_only`` leaves out the unused pixel branch."""
    skip = "d_pixels." if used_only and isinstance(model, DistanceModule) and not model.use_pixels else None
    return sum(p.numel() for name, p in model.named_parameters() if skip is None or not name.startswith(skip))


def noise_sweep(models, data: VehiclePairs, levels, seed: int = 0, box_kind: str = "corners",
                target: str = "centroid", same_offset: bool = False) -> dict:
    """Mean absolute distance error of every model at every noise level, with the noise drawn as in
    training (``same_offset``) and the same draws for every model at a level. Returns ``{"levels",
    "per_model": (models, levels), "mean", "min", "max", "per_frame": (models, levels, frames),
    "frame_pairs": (frames,)}``, the last two as :func:`frame_errors` gives them."""
    levels = [float(k) for k in levels]
    if not levels or any(k < 0 for k in levels):
        raise ValueError(f"levels must be a non-empty list of non-negative numbers, got {levels!r}")
    results = [[evaluate(m, data, k, seed + i, box_kind, target, same_offset) for i, k in enumerate(levels)]
               for m in models]
    errors = np.array([[r["mae_d"] for r in row] for row in results])
    per_frame = [[frame_errors(r, data.n_frames) for r in row] for row in results]
    return {"levels": levels, "per_model": errors.tolist(), "mean": errors.mean(0).tolist(),
            "min": errors.min(0).tolist(), "max": errors.max(0).tolist(),
            "per_frame": np.array([[f for f, _ in row] for row in per_frame]),
            "frame_pairs": per_frame[0][0][1]}


def error_by_off_axis_angle(result: dict, data: VehiclePairs, camera, edges_deg=(0, 15, 30, 45, 60, 90)) -> dict:
    """Position errors of an :func:`evaluate` result grouped by each vehicle's off-axis angle (of
    its clean box), and distance errors grouped by the larger angle of the pair. Returns per bin
    the mean errors and counts (bins with no vehicle give ``None``)."""
    v = data.vehicles
    pairs = data.pairs[result["pair_ids"]]
    angle_a = off_axis_angle_deg(camera, v["box_corners"][pairs[:, 0]])
    angle_b = off_axis_angle_deg(camera, v["box_corners"][pairs[:, 1]])
    angles = np.concatenate([angle_a, angle_b])
    position = np.concatenate([result["err_a"], result["err_b"]])
    widest = np.maximum(angle_a, angle_b)
    out = {"edges_deg": list(map(float, edges_deg)), "position_mae_m": [], "vehicles": [], "distance_mae_m": [], "pairs": []}
    for lo, hi in zip(edges_deg[:-1], edges_deg[1:]):
        inside, pair_inside = (angles >= lo) & (angles < hi), (widest >= lo) & (widest < hi)
        out["position_mae_m"].append(float(position[inside].mean()) if inside.any() else None)
        out["vehicles"].append(int(inside.sum()))
        out["distance_mae_m"].append(float(result["err_d"][pair_inside].mean()) if pair_inside.any() else None)
        out["pairs"].append(int(pair_inside.sum()))
    return out


RUN_ARMS = ("no_pixel", "pixels", "control")


def module_from_state(state: dict, use_pixels: bool, image_size, crop_size: int = 32, device: str = "cpu"):
    """A :class:`DistanceModule` with the weights ``state`` (a ``state_dict``), on ``device``."""
    model = DistanceModule(use_pixels=use_pixels, image_size=tuple(image_size), crop_size=crop_size)
    model.load_state_dict(state)
    return model.to(device)


def distance_run(spec: dict) -> dict:
    """One training run of notebook 06, as a job of :mod:`thesislib.jobs`: ``spec["arm"]`` one of
    :data:`RUN_ARMS` (``no_pixel`` by :func:`train_no_pixel`; ``pixels`` and ``control`` by
    :func:`train_with_pixels` and :func:`train_control`, started from the no-pixel run whose job
    folder is ``spec["start_from"]``), on the data sets ``spec["train"]`` and ``spec["validation"]``
    (``[folder, n_frames]`` of :func:`~thesislib.traffic.sim.frames.generate_dataset`, relative to the
    repository root or absolute), with the :class:`TrainConfig` fields ``spec["config"]``,
    ``spec["seed"]``, ``spec["crop_size"]`` and ``spec["device"]`` (chosen where the job runs).
    Returns the module's ``state`` and its training ``history``."""
    from ..jobs import read_output
    from ..reproducibility import choose_device
    from ..results import repo_root

    if spec["arm"] not in RUN_ARMS:
        raise ValueError(f"arm must be one of {', '.join(RUN_ARMS)}; got {spec['arm']!r}")
    train_data, val_data = (VehiclePairs(repo_root() / spec[k][0], spec[k][1]) for k in ("train", "validation"))
    config, device = TrainConfig(**spec["config"]), choose_device(spec["device"])
    if spec["arm"] == "no_pixel":
        model, history = train_no_pixel(train_data, val_data, config, seed=spec["seed"], device=device,
                                        crop_size=spec["crop_size"])
    else:
        start = read_output(repo_root() / spec["start_from"])["state"]
        boxes_from = module_from_state(start, False, train_data.image_size, spec["crop_size"], device)
        second = train_with_pixels if spec["arm"] == "pixels" else train_control
        model, history = second(train_data, val_data, config, boxes_from, seed=spec["seed"])
    return {"state": model.state_dict(), "history": history}


def planned_runs(params: dict, train: tuple, validation: tuple, root) -> tuple[list, list]:
    """Notebook 06's training runs as jobs of :mod:`thesislib.jobs`, from its resolved ``params``
    and its data sets ``(folder, n_frames)``: the first stage (the no-pixel runs, then the extra
    experiments' closest-distance and mask-box runs) and the second (D_d and its control arm, each
    run r started from no-pixel run r's folder under ``root``). The notebook submits them; ``make
    plan-full`` lists them."""
    from dataclasses import replace

    from ..jobs import Job, relative

    first, second = thesis_schedule(params["epochs_no_pixel"], params["epochs_pixels"], params["cosine_periods"],
                                    params["k_noise"], params["noise_draws"] == "shared", eval_seed=params["seed"])
    spec = lambda arm, config, seed, **more: {"arm": arm, "config": asdict(config), "seed": params["seed"] + seed,
                                             "train": [relative(train[0]), int(train[1])],
                                             "validation": [relative(validation[0]), int(validation[1])],
                                             "crop_size": params["crop_size"], "device": params["device"], **more}
    runs, extra = params["runs_no_pixel"], params["extra_runs"]
    stage_one = ([Job(distance_run, spec("no_pixel", first, r)) for r in range(runs)]
                 + [Job(distance_run, spec("no_pixel", replace(first, target="closest"), 100 + r)) for r in range(extra)]
                 + [Job(distance_run, spec("no_pixel", replace(first, box_kind="mask"), r)) for r in range(extra)])
    start = lambda r: {"start_from": relative(stage_one[r].folder(root))}
    stage_two = [Job(distance_run, spec(arm, second, r, **start(r))) for arm in ("pixels", "control")
                 for r in range(params["runs_pixels"])]
    return stage_one, stage_two


def run_work(spec: dict) -> float:
    """A :func:`distance_run`'s work in frame-epochs (its epochs times its training frames; the
    pixel arms see images and weigh more per frame-epoch), for ``make plan-full``'s estimates."""
    return float(spec["config"]["epochs"] * spec["train"][1])
