"""A distance module's errors on a data set: per pair (:func:`evaluate`), per frame (the items of
:func:`thesislib.stats.compare`), under box noise of every level (:func:`noise_sweep`), and by the
vehicles' off-axis angle (:func:`error_by_off_axis_angle`)."""

from __future__ import annotations

import numpy as np
import torch

from ..dataset import VehiclePairs
from .batches import _device, _errors, _on, frame_batch
from .config import TrainConfig
from .module import DistanceModule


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
