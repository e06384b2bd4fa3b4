"""Whole frames as a batch: every detected vehicle of the frames cropped once (one noisy box per
vehicle, as a detector gives), every pair of them scored, and the three errors of a pair."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..dataset import VehiclePairs
from ..sim.boxes import noisy_boxes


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
