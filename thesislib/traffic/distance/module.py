"""The distance-estimation module D_d and its ablation D_d^no-pixel (thesis Section 4.5, Figure 4.9):
the network, its parameter count, and a module made from saved weights.

One branch, shared by both vehicles, turns a vehicle's 2D box into features: ``d_bbox`` (fully
connected layers on the box's normalised coordinates) and ``d_pixels`` (ResNet basic blocks, from
torchvision, on the ``roi_align`` crop of the image at the box). ``d_head`` takes both vehicles'
features and returns the two 3D positions and the distance. D_d^no-pixel is the same module with
the pixel features replaced by zeros.
"""

from __future__ import annotations

from typing import Callable

import torch
from torch import nn
from torchvision.models.resnet import BasicBlock

from ...arguments import integer
from ..dataset import VehiclePairs, crop_boxes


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



def count_parameters(model: nn.Module, used_only: bool = True) -> int:
    """Trainable parameters; for D_d^no-pixel, ``used_only`` leaves out the unused pixel branch."""
    skip = "d_pixels." if used_only and isinstance(model, DistanceModule) and not model.use_pixels else None
    return sum(p.numel() for name, p in model.named_parameters() if skip is None or not name.startswith(skip))



def module_from_state(state: dict, use_pixels: bool, image_size, crop_size: int = 32, device: str = "cpu"):
    """A :class:`DistanceModule` with the weights ``state`` (a ``state_dict``), on ``device``."""
    model = DistanceModule(use_pixels=use_pixels, image_size=tuple(image_size), crop_size=crop_size)
    model.load_state_dict(state)
    return model.to(device)
