"""RoI align with one sample per output cell, computed by ``grid_sample``, for training on the CPU.

torchvision's ``roi_align`` is the reference: :func:`roi_align_single` returns its numbers (up to
float rounding; ``tests/test_roi_align.py`` compares both, values and gradients, aligned or not,
boxes inside, across and outside the map) for ``sampling_ratio=1``, the setting of the detector's
box head and of the relationship modules. The reason for a second path is the backward pass:
torchvision's CPU kernel of the gradient scatters one sample at a time on one thread, and it took
about a third of a detector training step and a fifth of a relationship module's;
``grid_sample``'s backward is vectorised (``benchmarks/bench_chapter3_runs.py`` times both side by
side). Half-precision maps (a detector under bfloat16 autocast) are cropped in float32 and the
crops returned in the maps' precision, as torchvision's autocast kernel does.

With one sample, output cell ``(i, j)`` of a box ``(x1, y1, x2, y2)`` (in map units after
``spatial_scale``, minus half a cell when ``aligned``) reads the map at
``(x1 + (j + 1/2) w / size, y1 + (i + 1/2) h / size)`` by bilinear interpolation, where a point
within one cell outside the map reads the nearest border (``grid_sample``'s ``border`` padding with
``align_corners=True`` does exactly that) and a point farther out reads 0. Without ``aligned``,
boxes narrower or lower than one cell are widened to one cell, as torchvision does.

:class:`SingleScaleRoIAlign` is the drop-in for torchvision's ``MultiScaleRoIAlign`` on one map,
as Faster R-CNN's ``box_roi_pool``.
"""

from __future__ import annotations

import math
from typing import Sequence

import torch
import torch.nn.functional as F
from torchvision.ops import MultiScaleRoIAlign


def roi_align_single(features: torch.Tensor, rois: torch.Tensor, output_size: int, spatial_scale: float,
                     aligned: bool = False) -> torch.Tensor:
    """torchvision's ``roi_align(features, rois, output_size, spatial_scale, sampling_ratio=1,
    aligned)`` for ``rois`` ``(K, 5)`` (image index, ``x1, y1, x2, y2``): ``(K, C, size, size)``."""
    if features.ndim != 4:
        raise ValueError(f"features must be (B, C, H, W), got {tuple(features.shape)}")
    if rois.ndim != 2 or rois.shape[1] != 5:
        raise ValueError(f"rois must be (K, 5): image index, x1, y1, x2, y2; got {tuple(rois.shape)}")
    size, (height, width) = int(output_size), features.shape[-2:]
    if len(rois) == 0:
        return features.new_zeros(0, features.shape[1], size, size)
    if features.dtype in (torch.float16, torch.bfloat16):  # as torchvision under autocast: float32 inside
        with torch.autocast(features.device.type, enabled=False):
            return roi_align_single(features.float(), rois.float(), output_size, spatial_scale, aligned).to(features.dtype)
    rois = rois.to(features.dtype)
    offset = 0.5 if aligned else 0.0
    low = rois[:, 1:3] * spatial_scale - offset  # (K, 2): x, y
    extent = rois[:, 3:5] * spatial_scale - offset - low
    if not aligned:
        extent = extent.clamp_min(1.0)
    steps = (torch.arange(size, dtype=features.dtype, device=features.device) + 0.5) / size
    xs = low[:, 0, None] + steps * extent[:, 0, None]  # (K, size)
    ys = low[:, 1, None] + steps * extent[:, 1, None]
    inside = (((ys >= -1) & (ys <= height))[:, :, None] & ((xs >= -1) & (xs <= width))[:, None, :])
    gx = 2 * xs / max(width - 1, 1) - 1
    gy = 2 * ys / max(height - 1, 1) - 1
    grid = torch.stack(torch.broadcast_tensors(gx[:, None, :], gy[:, :, None]), dim=-1)  # (K, size, size, 2)
    image = rois[:, 0].long()
    # grid_sample pairs grid n with map n: lay the RoIs of each image side by side on one grid
    order = torch.argsort(image, stable=True)
    counts = torch.bincount(image, minlength=len(features)).tolist()
    pieces = []
    for b, grid_b in enumerate(grid[order].split(counts)):
        if len(grid_b):
            sampled = F.grid_sample(features[b:b + 1], grid_b.reshape(1, -1, size, 2), mode="bilinear",
                                    padding_mode="border", align_corners=True)  # (1, C, n * size, size)
            pieces.append(sampled[0].unflatten(1, (len(grid_b), size)).transpose(0, 1))
    sampled = torch.cat(pieces)
    crops = sampled.new_empty(sampled.shape).index_copy(0, order, sampled)  # back in the order of rois
    return crops * inside[:, None].to(crops.dtype)


class SingleScaleRoIAlign(MultiScaleRoIAlign):
    """``MultiScaleRoIAlign(featmap_names=[name], output_size, sampling_ratio=1)`` for one map,
    by :func:`roi_align_single`: its scale is the map's size over the image's, rounded to a power
    of two as torchvision rounds it. (A subclass, because Faster R-CNN accepts no other type.)"""

    def __init__(self, name: str = "0", output_size: int = 7):
        super().__init__([name], output_size, sampling_ratio=1)
        self.name, self.size = name, int(output_size)

    def forward(self, features: dict[str, torch.Tensor], boxes: Sequence[torch.Tensor],
                image_shapes: Sequence[tuple[int, int]]) -> torch.Tensor:
        x = features[self.name]
        # torchvision's rule: the map's height over the largest image height, to the nearest power of 2
        scale = 2.0 ** round(math.log2(x.shape[-2] / max(s[0] for s in image_shapes)))
        rois = torch.cat([torch.cat([torch.full((len(b), 1), float(k), dtype=b.dtype, device=b.device), b], 1)
                          for k, b in enumerate(boxes)])
        return roi_align_single(x, rois, self.size, scale, aligned=False)
