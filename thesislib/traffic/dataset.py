"""The pairs of detected vehicles in simulated intersection frames (notebooks 06, 07 and 08).

:class:`VehiclePairs` serves every pair of detected vehicles of a frame data set
(:func:`thesislib.traffic.sim.frames.generate_dataset`), with their crops taken by
:func:`crop_boxes` (torchvision's ``roi_align``).
"""

from __future__ import annotations

import weakref
from itertools import combinations
from pathlib import Path

import numpy as np

from ..arguments import integer
from .. import shards
from .sim.frames import FRAMES_PER_SHARD, camera_from_vector


FLOAT_FRAMES_BUDGET = 3 * 2 ** 30  # bytes of float frames that VehiclePairs.float_frame keeps in one process
_float_bytes = 0  # kept now, over every data set of the process


def _release(nbytes: int) -> None:
    global _float_bytes
    _float_bytes -= nbytes


def crop_boxes(images, image_index, boxes, size: int = 32):
    """Crops ``(K, 3, size, size)`` of ``images`` ``(F, 3, H, W)`` at ``boxes`` ``(K, 4)`` (pixels,
    clipped to the image) with torchvision's ``roi_align``."""
    import torch
    from torchvision.ops import roi_align

    boxes = torch.as_tensor(boxes, dtype=images.dtype, device=images.device)
    h, w = images.shape[-2:]
    boxes = torch.stack([boxes[:, 0].clamp(0, w), boxes[:, 1].clamp(0, h), boxes[:, 2].clamp(0, w),
                         boxes[:, 3].clamp(0, h)], dim=1)
    index = torch.as_tensor(image_index, dtype=images.dtype, device=images.device).reshape(-1, 1)
    rois = torch.cat([index, boxes], dim=1)
    return roi_align(images, rois, output_size=(size, size), spatial_scale=1.0, sampling_ratio=2, aligned=True)


class VehiclePairs:
    """Every pair ``(A, B)`` of detected vehicles of the first ``n_frames`` frames of a data set.

    ``vehicles`` holds one array per ground-truth field (``frame``, ``corners3d``, ``centroid``,
    ``box_corners``, ``box_mask``, ``kind``, ``yaw``, ``size``, ``visible_fraction``), one row
    per detected vehicle; ``pairs`` ``(P, 2)`` indexes them, with the centre-to-centre
    ``distance_m`` and the ``closest_m`` distance between the two oriented 3D boxes of each pair.
    ``frame_vehicles[f]`` and ``frame_pairs[f]`` list frame ``f``'s vehicles and pairs, so a batch
    can be made of whole frames. Images stay ``uint8`` (``rgb``, ``(F, 3, H, W)``);
    :meth:`float_images` converts the frames a batch needs for :func:`crop_boxes`.
    """

    def __init__(self, folder, n_frames: int | None = None):
        import torch

        from .sim.separation import closest_distances

        self.folder = Path(folder)
        files = sorted(self.folder.glob("shard-*.npz"))
        expected = [self.folder / f"shard-{k:05d}.npz" for k in range(len(files))]
        if not files or files != expected:
            raise ValueError(f"folder {self.folder} has no or missing shards; run generate_dataset first")
        total = len(files) * FRAMES_PER_SHARD
        n = total if n_frames is None else n_frames
        integer("n_frames", n, low=1, high=total, unit=f"for {self.folder}")
        parts = []
        for k, path in enumerate(files[: -(-n // FRAMES_PER_SHARD)]):
            parts.append(shards.load(path, "thesislib.traffic.generate_dataset (notebook 06, which calls it)"))
            parts[-1]["frame"] = parts[-1]["frame"] + k * FRAMES_PER_SHARD
        cat = lambda key: np.concatenate([p[key] for p in parts])
        vehicles = {key: cat(key) for key in ("frame", "corners3d", "centroid", "box_corners", "box_mask", "kind",
                                              "yaw", "size", "visible_fraction")}
        keep = vehicles["frame"] < n
        self.rgb = torch.from_numpy(cat("rgb")[:n]).permute(0, 3, 1, 2).contiguous()
        self.image_size = (int(self.rgb.shape[-1]), int(self.rgb.shape[-2]))
        self.seeds = cat("seeds")[:n]
        with_poses = all("pose" in p for p in parts)  # shards written before poses were stored have none
        self.poses = cat("pose")[:n] if with_poses else None  # (x, y, height, pitch, yaw) of each frame's camera
        self.cameras = [camera_from_vector(p) for p in self.poses] if with_poses else None
        self._index({key: value[keep] for key, value in vehicles.items()}, int(n))
        v = self.vehicles
        self.closest_m = closest_distances(v["centroid"], v["size"], v["yaw"], self.pairs)

    @classmethod
    def from_arrays(cls, vehicles: dict, n_frames: int, image_size, closest_m) -> "VehiclePairs":
        """Pairs of vehicles given as arrays (``frame``, ``centroid``, ``box_corners``, ``size``,
        ``yaw``, ... one row per vehicle), without images (for D_d^no-pixel): notebook 08's frames.
        ``closest_m(vehicles, pairs)`` returns the closest distance of each pair."""
        self = cls.__new__(cls)
        self.folder, self.rgb, self.seeds, self.poses, self.cameras = None, None, None, None, None
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self._index({k: np.asarray(v) for k, v in vehicles.items()}, int(n_frames))
        self.closest_m = np.asarray(closest_m(self.vehicles, self.pairs), dtype=float)
        return self

    def subset(self, frames) -> "VehiclePairs":
        """The pairs of the frames ``frames`` alone (indices into this set, each at most once),
        renumbered ``0 .. len(frames) - 1`` in the order given: a run's draw from a pool of frames."""
        frames = np.asarray(frames, dtype=np.int64).reshape(-1)
        if len(frames) == 0 or len(np.unique(frames)) != len(frames) or frames.min() < 0 or frames.max() >= self.n_frames:
            raise ValueError(f"frames must be distinct indices in [0, {self.n_frames}), at least one; got {frames!r}")
        new = type(self).__new__(type(self))
        new.folder, new.image_size = self.folder, self.image_size
        new.rgb = None if self.rgb is None else self.rgb[frames]
        new.seeds = None if self.seeds is None else self.seeds[frames]
        new.poses = None if self.poses is None else self.poses[frames]
        new.cameras = None if self.cameras is None else [self.cameras[f] for f in frames]
        renumber = np.full(self.n_frames, -1)
        renumber[frames] = np.arange(len(frames))
        keep = np.flatnonzero(renumber[self.vehicles["frame"]] >= 0)
        keep = keep[np.argsort(renumber[self.vehicles["frame"][keep]], kind="stable")]  # frame by frame, as loaded
        vehicles = {k: v[keep] for k, v in self.vehicles.items()}
        vehicles["frame"] = renumber[vehicles["frame"]]
        new._index(vehicles, len(frames))
        old_row = {tuple(keep[p]): i for i, p in enumerate(new.pairs)}  # a pair's rows in this set
        lookup = {tuple(p): i for i, p in enumerate(self.pairs)}
        new.closest_m = np.array([self.closest_m[lookup[key]] for key in old_row], dtype=float)
        return new

    def _index(self, vehicles: dict, n: int) -> None:
        self.vehicles = vehicles
        self.n_frames = n
        frames = self.vehicles["frame"]
        self.frame_vehicles = [np.flatnonzero(frames == f) for f in range(n)]
        pairs, self.frame_pairs = [], []
        for f, members in enumerate(self.frame_vehicles):
            start = sum(len(p) for p in pairs)
            pairs.append(np.array(list(combinations(members, 2)), dtype=np.int64).reshape(-1, 2))
            self.frame_pairs.append(np.arange(start, start + len(pairs[-1])))
        self.pairs = np.concatenate(pairs)
        v = self.vehicles
        self.distance_m = np.linalg.norm(v["centroid"][self.pairs[:, 1]] - v["centroid"][self.pairs[:, 0]], axis=1)

    def __len__(self) -> int:
        return len(self.pairs)

    def float_frame(self, frame: int):
        """Frame ``frame`` as ``(3, H, W)`` float32 in [0, 1], converted once and kept while the
        process's frames kept stay within :data:`FLOAT_FRAMES_BUDGET` bytes (a training run reads the
        same frames every epoch, and this set's frames never change; past the budget a frame is
        converted anew each time). The tensor may be shared: read it, never write to it."""
        global _float_bytes
        if self.rgb is None:
            raise ValueError("these pairs have no images (VehiclePairs.from_arrays): use a no-pixel module")
        kept = self.__dict__.setdefault("_float_frames", {})
        frame = int(frame)
        if frame in kept:
            return kept[frame]
        image = self.rgb[frame].float().div_(255.0)
        if _float_bytes + image.nbytes <= FLOAT_FRAMES_BUDGET:
            kept[frame] = image
            _float_bytes += image.nbytes
            weakref.finalize(self, _release, image.nbytes)
        return image

    def float_images(self, frames):
        """Frames ``frames`` as ``(len(frames), 3, H, W)`` float32 in [0, 1], a new tensor (of
        :meth:`float_frame`'s)."""
        import torch

        if self.rgb is None:
            raise ValueError("these pairs have no images (VehiclePairs.from_arrays): use a no-pixel module")
        frames = np.asarray(frames, dtype=np.int64).reshape(-1)
        if not len(frames):
            return self.rgb[:0].float()
        return torch.stack([self.float_frame(f) for f in frames])

    def __getitem__(self, index: int) -> dict:
        a, b = self.pairs[index]
        v = self.vehicles
        return {"frame": int(v["frame"][a]), "box_corners": v["box_corners"][[a, b]], "box_mask": v["box_mask"][[a, b]],
                "centroid": v["centroid"][[a, b]], "kind": v["kind"][[a, b]],
                "visible_fraction": v["visible_fraction"][[a, b]],
                "distance_m": float(self.distance_m[index]), "closest_m": float(self.closest_m[index])}
