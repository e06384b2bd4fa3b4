"""Boxes of object pairs and the crop of one box's map onto another box (thesis Sections 3.3-3.4).

Boxes are ``(x1, y1, x2, y2)`` in pixels, ``x1 < x2`` and ``y1 < y2`` (the thesis writes the same
corners as a 2 x 2 matrix; the equations are symmetric in the two axes, so the image's downward
``y`` changes nothing).

- :func:`union_boxes` -- VMRN's union box, eq. (3.6).
- :func:`intersection_margin_boxes` -- the intersection-with-margin ``B∩m``, eqs (3.9)-(3.10):
  the intersection grown by ``margin`` on every side, defined only where that grown box has a
  positive width and height, then clipped to the image (the thesis's "rule" that keeps corners
  inside the image). ``margin=0`` gives the plain intersection, eqs (3.7)-(3.8).
- :func:`crop_to_box` -- eqs (3.11)-(3.12): a map sampled on the grid of box ``B(v)``, read at
  the grid of box ``B(e)`` by bilinear interpolation (the "cont" of the thesis), and zero at grid
  points outside ``B(v)``. Both grids are axis-aligned, so the reading is separable: a target
  row's weights depend only on its ``y`` and a column's only on its ``x``, and the crop is two
  batched matrix products, ``Wy @ map @ Wx^T`` (:func:`axis_weights`). These are the numbers of
  torch's ``grid_sample`` (bilinear, border padding, ``align_corners=False``) times the inside
  mask, to float32 rounding (``tests/test_relations_models.py`` checks values and gradients against
  it), at about half its forward-plus-backward time on one CPU thread
  (``benchmarks/bench_crop_to_box.py``). :func:`crop_by_grid_sample` is that reference reading.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from ...arguments import number


def _check_boxes(boxes: torch.Tensor, name: str) -> torch.Tensor:
    if not isinstance(boxes, torch.Tensor) or boxes.ndim != 2 or boxes.shape[1] != 4:
        raise ValueError(f"{name} must be a tensor of shape (N, 4) holding x1, y1, x2, y2; got "
                         f"{getattr(boxes, 'shape', type(boxes).__name__)}")
    return boxes


def union_boxes(boxes_a: torch.Tensor, boxes_b: torch.Tensor) -> torch.Tensor:
    """Row-wise union boxes, eq. (3.6): the smallest box holding both boxes."""
    a, b = _check_boxes(boxes_a, "boxes_a"), _check_boxes(boxes_b, "boxes_b")
    return torch.cat([torch.minimum(a[:, :2], b[:, :2]), torch.maximum(a[:, 2:], b[:, 2:])], dim=1)


def intersection_margin_boxes(boxes_a: torch.Tensor, boxes_b: torch.Tensor, margin: float,
                              image_size: int | tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Row-wise ``B∩m`` of eqs (3.9)-(3.10); returns ``(boxes, defined)``.

    ``defined[k]`` is eq. (3.10): the intersection grown by ``margin`` has positive width and
    height. Where it holds, ``boxes[k]`` is that grown box clipped to the image
    ``[0, width] x [0, height]``; elsewhere ``boxes[k]`` is meaningless (zeros).
    """
    a, b = _check_boxes(boxes_a, "boxes_a"), _check_boxes(boxes_b, "boxes_b")
    number("margin", margin, low=0, unit="of pixels")
    height, width = (image_size, image_size) if isinstance(image_size, int) else image_size
    low = torch.maximum(a[:, :2], b[:, :2]) - margin
    high = torch.minimum(a[:, 2:], b[:, 2:]) + margin
    defined = (low < high).all(dim=1)
    limit = torch.tensor([width, height], dtype=a.dtype, device=a.device)
    low = torch.maximum(low, torch.zeros_like(low))
    high = torch.minimum(high, limit)
    defined &= (low < high).all(dim=1)  # a box grown from outside the image may clip to nothing
    boxes = torch.where(defined[:, None], torch.cat([low, high], dim=1), torch.zeros_like(a))
    return boxes, defined


def box_grid(boxes: torch.Tensor, size: int) -> torch.Tensor:
    """The centres of a ``size`` x ``size`` grid of cells over each box: ``(N, size, size, 2)``
    holding ``(x, y)``, rows along ``y``. These are the points where roi_align (aligned, one sample
    per cell) reads a box's map, so a map of a box is a function on this grid."""
    t = (torch.arange(size, dtype=boxes.dtype, device=boxes.device) + 0.5) / size
    x = boxes[:, 0, None] + t[None] * (boxes[:, 2] - boxes[:, 0])[:, None]
    y = boxes[:, 1, None] + t[None] * (boxes[:, 3] - boxes[:, 1])[:, None]
    return torch.stack(torch.broadcast_tensors(x[:, None, :], y[:, :, None]), dim=-1)


def axis_weights(coords: torch.Tensor, low: torch.Tensor, high: torch.Tensor, size: int) -> torch.Tensor:
    """``(N, T, size)`` linear-interpolation weights of the ``T`` points ``coords`` (``(N, T)``, one
    axis) on the ``size`` cell centres of the intervals ``[low, high]`` (``(N,)``): a point's
    position in cell units clamped to the outer centres (``grid_sample``'s border padding with
    ``align_corners=False``), and all weights zero for a point outside its interval."""
    u = (coords - low[:, None]) / (high - low).clamp_min(1e-6)[:, None] * size - 0.5
    u = u.clamp(0, size - 1)
    left = u.floor().clamp(max=size - 2) if size > 1 else torch.zeros_like(u)
    frac = (u - left)[..., None]
    cells = torch.arange(size, dtype=coords.dtype, device=coords.device)
    w = (cells == left[..., None]) * (1 - frac) + (cells == left[..., None] + 1) * frac
    inside = (coords >= low[:, None]) & (coords <= high[:, None])
    return w * inside[..., None].to(coords.dtype)


def crop_to_box(maps: torch.Tensor, map_boxes: torch.Tensor, target_boxes: torch.Tensor,
                size: int | None = None) -> torch.Tensor:
    """Eqs (3.11)-(3.12): each map, defined over its box, read on the grid of a target box.

    ``maps`` is ``(N, C, S, S)`` with map ``k`` sampled at :func:`box_grid` of ``map_boxes[k]``.
    The result is ``(N, C, size, size)`` (``size`` defaults to ``S``) at the grid of
    ``target_boxes[k]``: the bilinear interpolation of map ``k`` (its continuous version, clamped to
    the outer cell centres) where the grid point lies within ``map_boxes[k]``, and 0 elsewhere.
    """
    if maps.ndim != 4 or maps.shape[-1] != maps.shape[-2]:
        raise ValueError(f"maps must be (N, C, S, S), got {tuple(maps.shape)}")
    _check_boxes(map_boxes, "map_boxes")
    _check_boxes(target_boxes, "target_boxes")
    if not len(maps) == len(map_boxes) == len(target_boxes):
        raise ValueError(f"maps, map_boxes and target_boxes need one row each; got {len(maps)}, "
                         f"{len(map_boxes)}, {len(target_boxes)}")
    n, channels, s = maps.shape[:3]
    size = s if size is None else size
    points = box_grid(target_boxes, size)  # (N, size, size, 2): the columns' x, the rows' y
    wx = axis_weights(points[:, 0, :, 0], map_boxes[:, 0], map_boxes[:, 2], s)  # (N, size, S)
    wy = axis_weights(points[:, :, 0, 1], map_boxes[:, 1], map_boxes[:, 3], s)
    across = torch.bmm(maps.reshape(n, channels * s, s), wx.transpose(1, 2))  # (N, C*S, size)
    across = across.reshape(n, channels, s, size).transpose(1, 2).reshape(n, s, channels * size)
    return torch.bmm(wy, across).reshape(n, size, channels, size).transpose(1, 2)


def crop_by_grid_sample(maps: torch.Tensor, map_boxes: torch.Tensor, target_boxes: torch.Tensor,
                        size: int | None = None) -> torch.Tensor:
    """:func:`crop_to_box` through torch's ``grid_sample`` (bilinear, border padding,
    ``align_corners=False``) times the inside mask: the reference the tests and the benchmark hold
    the separable crop to (the library's path until issue 46; no model uses it)."""
    size = maps.shape[-1] if size is None else size
    points = box_grid(target_boxes, size)  # (N, size, size, 2)
    low, high = map_boxes[:, None, None, :2], map_boxes[:, None, None, 2:]
    inside = ((points >= low) & (points <= high)).all(dim=-1)  # (N, size, size)
    normalised = 2 * (points - low) / (high - low).clamp_min(1e-6) - 1  # -1, 1 at the box's edges
    sampled = F.grid_sample(maps, normalised, mode="bilinear", padding_mode="border", align_corners=False)
    return sampled * inside[:, None].to(maps.dtype)
