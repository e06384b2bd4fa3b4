"""Tracks of boxes across frames (beyond the thesis, notebook 08).

A plain tracking-by-detection scheme: each track predicts its next box with a constant velocity
(its last box moved by a running mean of its motion per frame), boxes are assigned to tracks by
``scipy.optimize.linear_sum_assignment`` on ``1 - IoU`` (torchvision's ``box_iou``), a pair with
IoU below ``min_iou`` is no match, unmatched boxes start tracks and a track that finds no box
coasts on its prediction for up to ``max_missed`` frames, which carries identities through short
occlusions.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment
from torchvision.ops import box_iou

from ...arguments import integer


def track_boxes(frames, boxes, min_iou: float = 0.2, max_missed: int = 5) -> np.ndarray:
    """Track ids ``(K,)`` for boxes ``(K, 4)`` seen in frames ``frames`` ``(K,)`` (integers, any
    order); ids count from 0 in order of creation."""
    frames = np.asarray(frames, dtype=np.int64)
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    if frames.shape != (len(boxes),):
        raise ValueError(f"frames must give one frame per box: {frames.shape} for {len(boxes)} boxes")
    if not 0 < min_iou <= 1:
        raise ValueError(f"min_iou must be in (0, 1], got {min_iou!r}")
    integer("max_missed", max_missed, low=0)
    ids = np.full(len(boxes), -1, dtype=np.int64)
    tracks: list[dict] = []  # last box, velocity per frame, last frame seen
    if not len(boxes):
        return ids
    for f in range(frames.min(), frames.max() + 1):
        rows = np.flatnonzero(frames == f)
        live = [k for k, t in enumerate(tracks) if f - t["seen"] <= max_missed + 1]
        if live and len(rows):
            predicted = np.array([tracks[k]["box"] + (f - tracks[k]["seen"]) * tracks[k]["velocity"] for k in live])
            iou = box_iou(torch.as_tensor(predicted), torch.as_tensor(boxes[rows])).numpy()
            r, c = linear_sum_assignment(1.0 - iou)
            pairs = [(live[a], rows[b]) for a, b in zip(r, c) if iou[a, b] >= min_iou]
        else:
            pairs = []
        matched = set()
        for k, row in pairs:
            t = tracks[k]
            t["velocity"] = 0.5 * t["velocity"] + 0.5 * (boxes[row] - t["box"]) / (f - t["seen"])
            t["box"], t["seen"] = boxes[row], f
            ids[row] = k
            matched.add(row)
        for row in rows:
            if row not in matched:
                ids[row] = len(tracks)
                tracks.append({"box": boxes[row], "velocity": np.zeros(4), "seen": f})
    return ids
