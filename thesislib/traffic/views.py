"""What a distance module's pixel branch sees of a box (notebook 07): three resamplings of a frame.

- ``planar``: the rectilinear image itself, cropped at the box (``roi_align``, as notebook 06);
- ``normalised``: a virtual pinhole camera at the real camera's centre, turned to look along the ray
  through the box's centre, whose image is resampled from the frame (``grid_sample``);
- ``spherical``: the directions around that ray on a Driscoll–Healy-type grid of the sphere
  (:func:`thesislib.spherical.grid.s2_grid`), for S² and SO(3) convolutions.

Both turned views share one frame per box: forward along the centre ray, "up" the world's vertical
made orthogonal to it (the camera's own up when the ray is within 6° of vertical, where the view's
roll then follows the camera), so turning the camera about its centre leaves them unchanged up to
how the 2D box itself moves: nearly so for a small, far vehicle, approximately for a near one.
Their field of view follows the box: the angle from the centre ray to the farthest corner ray, times
``margin`` (at most 80°). The planar crop covers the box enlarged by ``margin`` about its centre,
so all three views see the same surroundings; they still differ in sampling (``roi_align`` averages
four taps per pixel, ``grid_sample`` takes one). The spherical view maps the grid's
polar angle linearly onto that angular radius (the rim is the grid's south pole) and its azimuth to
the turn about the ray: the S² and SO(3) convolutions are then exactly equivariant to turning the
view about the ray, and the map is not an isometry of the sphere, which we state rather than hide.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from ..camera import WideAngleCamera
from ..checks import integer, number
from ..spherical.grid import s2_grid
from .dataset import crop_boxes

VIEWS = ("planar", "normalised", "spherical")


def box_rays(camera: WideAngleCamera, boxes) -> np.ndarray:
    """World directions ``(K, 5, 3)`` of each box's centre and its four corners."""
    b = np.asarray(boxes, float).reshape(-1, 4)
    u = np.stack([(b[:, 0] + b[:, 2]) / 2, b[:, 0], b[:, 2], b[:, 0], b[:, 2]], axis=1)
    v = np.stack([(b[:, 1] + b[:, 3]) / 2, b[:, 1], b[:, 1], b[:, 3], b[:, 3]], axis=1)
    return camera.ray(u, v)


def view_frames(camera: WideAngleCamera, boxes, margin: float = 1.25, min_radius_deg: float = 2.0):
    """Each box's view: rotations ``(K, 3, 3)`` whose rows are forward, right and up in the world,
    and the angular radius ``(K,)`` in radians that the view covers."""
    number("margin", margin, low=1.0, high=4.0)
    rays = box_rays(camera, boxes)
    forward = rays[:, 0]
    vertical = np.broadcast_to(np.array([0.0, 0.0, 1.0]), forward.shape)
    near_vertical = np.abs(forward[:, 2]) > np.cos(np.radians(6.0))
    reference = np.where(near_vertical[:, None], camera.rotation[2], vertical)
    up = reference - (reference * forward).sum(1, keepdims=True) * forward
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    right = np.cross(forward, up)
    angles = np.arccos(np.clip((rays[:, 1:] * forward[:, None]).sum(-1), -1, 1)).max(1)
    radius = np.clip(angles * margin, np.radians(min_radius_deg), np.radians(80.0))  # a pinhole view stays below 90°
    return np.stack([forward, right, up], axis=1), radius


def _sample(images, image_index, directions, camera_of, frames_h_w):
    """Bilinear samples of ``images`` along world ``directions`` ``(K, H, W, 3)``; zeros outside."""
    h, w = frames_h_w
    grids = np.empty(directions.shape[:-1] + (2,), dtype=np.float32)
    for k, camera in enumerate(camera_of):
        pixels = camera.project(camera.position + directions[k])
        grids[k, ..., 0] = (pixels[..., 0] / w) * 2 - 1
        grids[k, ..., 1] = (pixels[..., 1] / h) * 2 - 1
    grids = np.nan_to_num(grids, nan=-2.0)  # behind the camera: outside the image
    grid = torch.from_numpy(grids).to(images.device, images.dtype)
    index = torch.as_tensor(image_index, device=images.device, dtype=torch.long)
    return F.grid_sample(images[index], grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def normalised_directions(frames, radius, size: int) -> np.ndarray:
    """World directions ``(K, size, size, 3)`` of the pixels of each box's virtual pinhole camera
    (rows from top to bottom, columns left to right; half field of view ``radius``)."""
    integer("size", size, low=2, high=512)
    t = np.tan(radius)[:, None] * ((np.arange(size) + 0.5) / size * 2 - 1)[None]  # (K, size)
    x = t[:, None, :]  # right
    y = -t[:, :, None]  # up, rows go down
    local = np.stack(np.broadcast_arrays(np.ones_like(x + y), x + 0 * y, y + 0 * x), axis=-1)
    local /= np.linalg.norm(local, axis=-1, keepdims=True)
    return np.einsum("khwi,kij->khwj", local, frames)


def cap_directions(frames, radius, b: int) -> np.ndarray:
    """World directions ``(K, 2b, 2b, 3)`` of the S² grid of bandwidth ``b`` laid on each box's cap:
    polar index ``j`` at angle ``radius * beta_j / pi`` from the centre ray, azimuth ``alpha_k``
    about it (0 towards the view's up)."""
    beta, alpha = s2_grid(b)
    theta = radius[:, None, None] * (beta / np.pi)[None, :, None]
    a = alpha[None, None, :]
    local = np.stack(np.broadcast_arrays(np.cos(theta), np.sin(theta) * np.sin(a), np.sin(theta) * np.cos(a)), axis=-1)
    return np.einsum("khwi,kij->khwj", local, frames)


def box_views(view: str, images: torch.Tensor, image_index, boxes, cameras, size: int = 16,
              margin: float = 1.25) -> torch.Tensor:
    """Each box's pixels as ``view`` sees them: ``(K, 3, size, size)`` for every view (the spherical
    grid has bandwidth ``size // 2``). ``cameras[i]`` is the camera of ``images[i]``; ``image_index``
    ``(K,)`` and ``boxes`` ``(K, 4)`` (pixels) as :func:`thesislib.traffic.crop_boxes` takes them."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}; got {view!r}")
    integer("size", size, low=4, high=256)
    if view == "planar":
        boxes = torch.as_tensor(boxes, dtype=images.dtype)
        centre, half = (boxes[:, :2] + boxes[:, 2:]) / 2, (boxes[:, 2:] - boxes[:, :2]) / 2 * margin
        return crop_boxes(images, image_index, torch.cat([centre - half, centre + half], dim=1), size=size)
    index = np.asarray(torch.as_tensor(image_index).cpu(), dtype=np.int64)
    boxes_np = np.asarray(torch.as_tensor(boxes).detach().cpu(), dtype=float).reshape(-1, 4)
    directions = np.empty((len(boxes_np), size, size, 3))
    for i in np.unique(index):
        rows = np.flatnonzero(index == i)
        frames, radius = view_frames(cameras[i], boxes_np[rows], margin)
        directions[rows] = (normalised_directions(frames, radius, size) if view == "normalised"
                            else cap_directions(frames, radius, size // 2))
    return _sample(images, index, directions, [cameras[i] for i in index], images.shape[-2:])
