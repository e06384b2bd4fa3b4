"""What a distance module's pixel branch sees of a box (notebook 07): resamplings of a frame.

- ``planar``: the rectilinear image itself, at the box enlarged by ``margin`` about its centre;
- ``normalised``: a virtual pinhole camera at the real camera's centre, turned to look along the ray
  through the box's centre, whose field of view follows the box;
- ``spherical``: the sphere of directions around that ray, laid *isometrically* on the
  Driscoll–Healy grid of :func:`thesislib.spherical.grid.s2_grid`: the grid's polar angle is the
  true angle from the box's ray and its azimuth the turn about it, so the whole frame is on the
  sphere (directions the camera does not see are zeros) and a vehicle keeps its true angular size.
  ``spherical_map="stretched"`` is the earlier reading, kept as an option: the cap of the turned
  view's radius stretched over the whole grid (the rim at the grid's south pole), which is not an
  isometry.

Both turned views share one frame per box: forward along the centre ray, "up" the world's vertical
made orthogonal to it (the camera's own up when the ray is within 6° of vertical, where the view's
roll then follows the camera), so turning the camera about its centre leaves them unchanged up to
how the 2D box itself moves. The normalised view's field of view is the angle from the centre ray
to the farthest corner ray, times ``margin`` (at most 80°).

**One sampler for every view**: each output cell is the mean of ``taps`` × ``taps`` bilinear samples
spread evenly over the cell (as ``roi_align(sampling_ratio=2)`` does for ``taps=2``), each read from
the level of the frame's pyramid that the taps' spacing asks for (so that a coarse cell, as the
sphere's polar cells are, averages its area instead of aliasing), and a sample that falls outside
the image, or behind the camera, is zero, whatever the view (:func:`sample_cells`).
"""

from __future__ import annotations

import weakref

import numpy as np
import torch
import torch.nn.functional as F

from ...camera import WideAngleCamera
from ...arguments import integer, number
from ...spherical.grid import s2_grid

VIEWS = ("planar", "normalised", "spherical")
SPHERICAL_MAPS = ("isometric", "stretched")
TAPS = 2  # samples per output cell along each axis, for every view


def box_rays(camera: WideAngleCamera, boxes) -> np.ndarray:
    """World directions ``(K, 5, 3)`` of each box's centre and its four corners."""
    b = np.asarray(boxes, float).reshape(-1, 4)
    u = np.stack([(b[:, 0] + b[:, 2]) / 2, b[:, 0], b[:, 2], b[:, 0], b[:, 2]], axis=1)
    v = np.stack([(b[:, 1] + b[:, 3]) / 2, b[:, 1], b[:, 1], b[:, 3], b[:, 3]], axis=1)
    return camera.ray(u, v)


def view_frames(camera: WideAngleCamera, boxes, margin: float = 1.25, min_radius_deg: float = 2.0):
    """Each box's view: rotations ``(K, 3, 3)`` whose rows are forward, right and up in the world,
    and the angular radius ``(K,)`` in radians that the normalised view covers."""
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


def tap_positions(cells: int, taps: int = 1) -> np.ndarray:
    """Where the samples of ``cells`` output cells lie, as fractions of the whole side ``(cells *
    taps,)``: cell ``i``'s ``taps`` samples at ``(i + (t + 1/2) / taps) / cells``."""
    integer("taps", taps, low=1, high=8)
    return ((np.arange(cells)[:, None] + (np.arange(taps)[None] + 0.5) / taps) / cells).ravel()


def planar_pixels(boxes, size: int, margin: float = 1.25, taps: int = 1) -> np.ndarray:
    """Pixels ``(K, size * taps, size * taps, 2)`` (u, v) of the box enlarged by ``margin`` about its
    centre, rows from top to bottom."""
    b = np.asarray(boxes, float).reshape(-1, 4)
    centre, half = (b[:, :2] + b[:, 2:]) / 2, (b[:, 2:] - b[:, :2]) / 2 * margin
    s = tap_positions(size, taps) * 2 - 1
    u = centre[:, 0, None] + half[:, 0, None] * s[None]  # (K, n)
    v = centre[:, 1, None] + half[:, 1, None] * s[None]
    return np.stack(np.broadcast_arrays(u[:, None, :], v[:, :, None]), axis=-1)


def normalised_directions(frames, radius, size: int, taps: int = 1) -> np.ndarray:
    """World directions ``(K, size * taps, size * taps, 3)`` of each box's virtual pinhole camera
    (rows from top to bottom, columns left to right; half field of view ``radius``)."""
    integer("size", size, low=2, high=512)
    t = np.tan(radius)[:, None] * (tap_positions(size, taps) * 2 - 1)[None]  # (K, n)
    x = t[:, None, :]  # right
    y = -t[:, :, None]  # up, rows go down
    local = np.stack(np.broadcast_arrays(np.ones_like(x + y), x + 0 * y, y + 0 * x), axis=-1)
    local /= np.linalg.norm(local, axis=-1, keepdims=True)
    return _turned(local, frames)


def _turned(local, frames) -> np.ndarray:
    """Directions ``local`` ``(K, H, W, 3)`` in each box's frame ``frames`` ``(K, 3, 3)`` (rows
    forward, right, up) as world directions: ``local @ frames`` per box."""
    k = len(frames)
    return (np.ascontiguousarray(local).reshape(k, -1, 3) @ frames).reshape(local.shape)


def cap_directions(frames, b: int, taps: int = 1, radius=None) -> np.ndarray:
    """World directions ``(K, 2b * taps, 2b * taps, 3)`` of the S² grid of bandwidth ``b`` about each
    box's centre ray: polar index ``j`` at angle ``beta_j`` (isometric: the true angle) or, given
    ``radius`` ``(K,)``, at ``radius * beta_j / pi`` (the stretched cap); azimuth ``alpha_k`` about
    the ray, 0 towards the view's up. With ``taps > 1`` each cell's samples spread over its polar
    and azimuthal extent, the cell's centre (the grid's point) in their middle."""
    integer("b", b, low=1, high=256)
    beta = np.pi * tap_positions(2 * b, taps)  # cell j spans [pi j / 2b, pi (j + 1) / 2b]: its centre beta_j
    alpha = 2 * np.pi * (tap_positions(2 * b, taps) - 0.5 / (2 * b))  # cell k centred on alpha_k = 2 pi k / 2b
    theta = beta[None, :, None] if radius is None else np.asarray(radius, float)[:, None, None] * (beta / np.pi)[None, :, None]
    a = alpha[None, None, :]
    local = np.stack(np.broadcast_arrays(np.cos(theta), np.sin(theta) * np.sin(a), np.sin(theta) * np.cos(a)), axis=-1)
    return _turned(np.broadcast_to(local, (len(frames),) + local.shape[1:]), np.asarray(frames, float))


def direction_pixels(cameras, directions) -> np.ndarray:
    """Rectilinear pixels ``(K, ..., 2)`` of world ``directions`` ``(K, ..., 3)`` seen from
    ``cameras[k]``'s centre; NaN behind the camera."""
    rotations = {id(c): c.rotation for c in {id(c): c for c in cameras}.values()}  # once per camera, not per box
    rotation = np.stack([rotations[id(c)] for c in cameras])  # (K, 3, 3): rows forward, right, up
    focal = np.array([c.focal_px for c in cameras])
    centre = np.array([c.centre for c in cameras], float)
    k = len(cameras)
    local = np.ascontiguousarray(directions).reshape(k, -1, 3) @ rotation.transpose(0, 2, 1)
    local = local.reshape(directions.shape)
    depth = np.where(local[..., 0] > 1e-9, local[..., 0], np.nan)
    shape = (-1,) + (1,) * (directions.ndim - 2)
    u = centre[:, 0].reshape(shape) + focal.reshape(shape) * local[..., 1] / depth
    v = centre[:, 1].reshape(shape) - focal.reshape(shape) * local[..., 2] / depth
    return np.stack([u, v], axis=-1)


LEVELS = 5  # the frame and four halvings of it: the area a tap averages grows with the taps' spacing


def tap_levels(pixels) -> np.ndarray:
    """Each tap's level ``(K, H, W)`` of the frame's pyramid: ``floor(log2(spacing))`` of its
    spacing in pixels from its neighbouring taps (the larger of rows and columns), in ``[0, LEVELS)``,
    so that a tap reads the frame averaged over about the area between taps (level 0 where the taps
    lie at most 2 pixels apart, or behind the camera)."""
    p = np.asarray(pixels, dtype=np.float64)
    rows = np.linalg.norm(np.diff(p, axis=1), axis=-1)
    cols = np.linalg.norm(np.diff(p, axis=2), axis=-1)
    rows = np.concatenate([rows, rows[:, -1:]], axis=1)
    cols = np.concatenate([cols, cols[:, :, -1:]], axis=2)
    spacing = np.nan_to_num(np.fmax(rows, cols), nan=1.0)
    return np.clip(np.floor(np.log2(np.maximum(spacing, 1.0))), 0, LEVELS - 1).astype(np.int64)


def frame_pyramid(images: torch.Tensor) -> list[torch.Tensor]:
    """Levels ``1 .. LEVELS - 1`` of the frames' pyramid ``(F, 3, H, W)``: each the 2 x 2 means of
    the level below (a last odd row or column averaged alone)."""
    levels, level = [], images
    for _ in range(LEVELS - 1):
        level = F.avg_pool2d(level, 2, ceil_mode=True)
        levels.append(level)
    return levels


_PYRAMIDS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def cached_pyramids(data, frames) -> list[list[torch.Tensor]]:
    """Each frame's pyramid, ``[frame, *frame_pyramid(frame)]`` (levels ``(3, h, w)``, the frame
    itself first), of the frames ``frames`` of the data set ``data`` (its
    :meth:`~thesislib.traffic.dataset.VehiclePairs.float_frame`), computed once per data set and
    frame and kept while ``data`` lives and keeps the frame itself (within
    :data:`~thesislib.traffic.dataset.FLOAT_FRAMES_BUDGET`; else built anew each time): a data set's
    frames never change, and a training run asks for the same frames every epoch. The tensors may be
    shared: read them, never write to them."""
    store = _PYRAMIDS.setdefault(data, {})
    frames = [int(f) for f in np.asarray(frames).reshape(-1)]
    out = []
    for f in frames:
        if f in store:
            out.append(store[f])
            continue
        frame = data.float_frame(f)
        pyramid = [frame, *(level[0] for level in frame_pyramid(frame[None]))]
        if data.float_frame(f) is frame:  # kept by the data set (within its budget): keep the levels too
            store[f] = pyramid
        out.append(pyramid)
    return out


def sample_cells(images, image_index, pixels, taps: int, pyramids=None, device=None) -> torch.Tensor:
    """``(K, 3, H, W)``: the mean of each cell's ``taps`` × ``taps`` bilinear samples of
    ``images[image_index[k]]`` at ``pixels`` ``(K, H * taps, W * taps, 2)`` (u, v: pixel centres at
    half-integers), each tap read from the level of the frame's pyramid that its spacing asks for
    (:func:`tap_levels`: 2 x 2 means of the level below; the same rule for every view); a sample
    outside the image or NaN (behind the camera) is zero. ``pyramids[i]``, when given, is image
    ``i``'s pyramid, the image first (:func:`cached_pyramids`): then ``images`` may be ``None``,
    and nothing is computed again. The cells are on ``device`` (default: the images')."""
    first = images[0] if pyramids is None else pyramids[0][0]
    channels, (h, w) = first.shape[0], first.shape[-2:]
    device = first.device if device is None else torch.device(device)
    p = np.asarray(pixels, dtype=np.float64)
    grid = np.stack([p[..., 0] / w * 2 - 1, p[..., 1] / h * 2 - 1], axis=-1)  # the same at every level
    grid = torch.from_numpy(np.nan_to_num(grid, nan=-2.0).astype(np.float32)).to(device, first.dtype)
    k, rows, cols = grid.shape[:3]
    levels = tap_levels(p).reshape(k, rows * cols)  # each box's taps
    index = np.asarray(image_index, dtype=np.int64)
    grid = grid.reshape(-1, 2)
    samples = torch.zeros((channels, k * rows * cols), device=device, dtype=first.dtype)
    taps_of = np.arange(k * rows * cols).reshape(k, rows * cols)
    for i in np.unique(index):  # one call per frame and level, with just the taps that read that level
        mine = np.flatnonzero(index == i)
        level_image = (images[int(i)] if pyramids is None else pyramids[int(i)][0]).to(device)[None]
        for level in range(int(levels[mine].max()) + 1):
            if level:
                level_image = (F.avg_pool2d(level_image, 2, ceil_mode=True) if pyramids is None
                               else pyramids[int(i)][level].to(device)[None])
            at = torch.as_tensor(taps_of[mine][levels[mine] == level], device=device)
            if len(at):
                samples[:, at] = F.grid_sample(level_image, grid[at].reshape(1, 1, -1, 2), mode="bilinear",
                                               padding_mode="zeros", align_corners=False)[0, :, 0]
    samples = samples.reshape(channels, k, rows, cols).transpose(0, 1)
    return F.avg_pool2d(samples, taps) if taps > 1 else samples


def box_views(view: str, images: torch.Tensor, image_index, boxes, cameras, size: int = 16, margin: float = 1.25,
              taps: int = TAPS, spherical_map: str = "isometric", pyramids=None, device=None) -> torch.Tensor:
    """Each box's pixels as ``view`` sees them: ``(K, 3, size, size)`` for every view (the spherical
    grid has bandwidth ``size // 2``). ``cameras[i]`` is the camera of ``images[i]``; ``image_index``
    ``(K,)`` and ``boxes`` ``(K, 4)`` (pixels); ``pyramids`` and ``device`` as :func:`sample_cells`'
    (with cached pyramids, ``images`` may be ``None``). Every view goes through :func:`sample_cells`."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}; got {view!r}")
    if spherical_map not in SPHERICAL_MAPS:
        raise ValueError(f"spherical_map must be one of {', '.join(SPHERICAL_MAPS)}; got {spherical_map!r}")
    integer("size", size, low=4, high=256)
    index = np.asarray(torch.as_tensor(image_index).cpu(), dtype=np.int64)
    boxes_np = np.asarray(torch.as_tensor(boxes).detach().cpu(), dtype=float).reshape(-1, 4)
    if view == "planar":
        return sample_cells(images, index, planar_pixels(boxes_np, size, margin, taps), taps, pyramids, device)
    frames, radius = np.empty((len(boxes_np), 3, 3)), np.empty(len(boxes_np))
    for i in np.unique(index):
        rows = np.flatnonzero(index == i)
        frames[rows], radius[rows] = view_frames(cameras[i], boxes_np[rows], margin)
    if view == "normalised":
        directions = normalised_directions(frames, radius, size, taps)
    else:
        directions = cap_directions(frames, size // 2, taps, radius if spherical_map == "stretched" else None)
    pixels = direction_pixels([cameras[i] for i in index], directions)
    return sample_cells(images, index, pixels, taps, pyramids, device)
