"""2D boxes of vehicles and the thesis's box-noise model (Section 4.5)."""

from __future__ import annotations

import numpy as np

from ...arguments import number


def corner_box(pixels: np.ndarray) -> np.ndarray:
    """The thesis's 2D box: the axis-aligned box around the projected 3D corners ``(8, 2)``
    (or ``(..., 8, 2)``), as ``x1, y1, x2, y2``. It contains the vehicle's silhouette, and is
    usually too large."""
    pixels = np.asarray(pixels, dtype=float)
    return np.concatenate([pixels.min(axis=-2), pixels.max(axis=-2)], axis=-1)


def noisy_boxes(boxes, k_noise: float, rng: np.random.Generator, same_offset: bool = False) -> np.ndarray:
    """The thesis's noise: every coordinate moves by ``k_noise`` times a uniform draw in
    ``[-width, width]`` (x) or ``[-height, height]`` (y) of its box.

    The thesis's formula can be read with one draw shared by both corners (the box translates:
    ``same_offset=True``) or with independent draws per corner (the default: the box also changes
    size). Boxes are ``(..., 4)`` as ``x1, y1, x2, y2``; a corner pair that crosses is swapped back
    so the result is always a valid box.
    """
    number("k_noise", k_noise, low=0)
    boxes = np.asarray(boxes, dtype=float)
    if boxes.shape[-1:] != (4,):
        raise ValueError(f"boxes must have shape (..., 4) as x1, y1, x2, y2; got {boxes.shape}")
    if np.any(boxes[..., 2] < boxes[..., 0]) or np.any(boxes[..., 3] < boxes[..., 1]):
        raise ValueError("boxes must have x2 >= x1 and y2 >= y1")
    size = np.concatenate([boxes[..., 2:] - boxes[..., :2]] * 2, axis=-1)
    if same_offset:
        draw = rng.uniform(-1.0, 1.0, size=boxes.shape[:-1] + (2,))
        draw = np.concatenate([draw, draw], axis=-1)
    else:
        draw = rng.uniform(-1.0, 1.0, size=boxes.shape)
    out = boxes + k_noise * draw * size
    x = np.sort(out[..., [0, 2]], axis=-1)
    y = np.sort(out[..., [1, 3]], axis=-1)
    return np.stack([x[..., 0], y[..., 0], x[..., 1], y[..., 1]], axis=-1)
