"""Data sets of simulated intersection frames and the pairs of detected vehicles in them.

Frames are simulated in shards of ``FRAMES_PER_SHARD``, written atomically (temporary name, then
rename) in ``<root>/<key>/``, where ``key`` hashes the settings, the seed, the PyBullet version and
the source of every thesislib module the simulator imports (the camera included;
:mod:`thesislib.codehash`), so a changed setting never reuses old files and an interrupted run resumes
from its whole shards. Frame ``k`` is ``simulate_frame(seed * 1_000_000 + k)``. Each shard keeps the
images (so that crops can follow noisy boxes at training time) and, for every detected vehicle,
its ground truth. :class:`VehiclePairs` serves every pair of detected vehicles of a frame, with
their crops taken by :func:`crop_boxes` (torchvision's ``roi_align``).
"""

from __future__ import annotations

import hashlib
import json
import weakref
from dataclasses import asdict
from importlib import metadata
from itertools import combinations
from pathlib import Path

import numpy as np

from ..checks import integer
from .. import shards
from ..camera import WideAngleCamera
from ..codehash import source_digest
from ..results import atomic_write_npz, atomic_write_text, repo_root
from .poses import PoseRanges, camera_from_vector, pose_vector
from .scene import VEHICLE_KINDS, intersection_camera, simulate_frame

FRAMES_PER_SHARD = 8
SEED_STRIDE = 1_000_000
KINDS = tuple(VEHICLE_KINDS)


FLOAT_FRAMES_BUDGET = 3 * 2 ** 30  # bytes of float frames that VehiclePairs.float_frame keeps in one process
_float_bytes = 0  # kept now, over every data set of the process


def _release(nbytes: int) -> None:
    global _float_bytes
    _float_bytes -= nbytes


def default_root() -> Path:
    return repo_root() / "data" / "traffic"


def _poses_dict(poses: tuple[PoseRanges, str] | None):
    return None if poses is None else {"ranges": asdict(poses[0]), "set": poses[1]}


def dataset_folder(root, seed: int, camera: WideAngleCamera, max_distance_m: float,
                   poses: tuple[PoseRanges, str] | None = None, visible_fraction: bool = True) -> Path:
    cam = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(camera).items()}
    settings = {"seed": seed, "camera": cam, "max_distance_m": max_distance_m, "per_shard": FRAMES_PER_SHARD,
                "pybullet": metadata.version("pybullet")}
    if poses is not None:  # frames of moving cameras: the pose ranges and the set are part of the key
        settings["poses"] = _poses_dict(poses)
    if not visible_fraction:  # frames without it are another data set
        settings["visible_fraction"] = False
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())  # every thesislib module the generator runs
    return Path(root) / f"frames-{digest.hexdigest()[:12]}"


def _make_shard(job) -> str:
    folder, index, seed, camera_dict, max_distance_m, poses, visible_fraction = job
    seeds = [seed * SEED_STRIDE + index * FRAMES_PER_SHARD + k for k in range(FRAMES_PER_SHARD)]
    if poses is None:
        cameras = [WideAngleCamera(**camera_dict)] * len(seeds)
    else:
        ranges = PoseRanges(**{k: tuple(v) if isinstance(v, list) else v for k, v in poses["ranges"].items()})
        cameras = [ranges.camera(s, poses["set"]) for s in seeds]
    frames = [simulate_frame(s, camera=c, max_distance_m=max_distance_m, visible_fraction=visible_fraction)
              for s, c in zip(seeds, cameras)]
    rows = [(f, v) for f, frame in enumerate(frames) for v in frame.detected
            if v["box_corners"] is not None and v["box_mask"] is not None]
    arrays = {
        "rgb": np.stack([frame.rgb for frame in frames]),
        "seeds": np.array([frame.seed for frame in frames], dtype=np.int64),
        "pose": np.stack([pose_vector(c) for c in cameras]),
        "frame": np.array([f for f, _ in rows], dtype=np.int64),
        "corners3d": np.array([v["corners3d"] for _, v in rows], dtype=np.float64).reshape(-1, 8, 3),
        "centroid": np.array([v["centroid"] for _, v in rows], dtype=np.float64).reshape(-1, 3),
        "box_corners": np.array([v["box_corners"] for _, v in rows], dtype=np.float32).reshape(-1, 4),
        "box_mask": np.array([v["box_mask"] for _, v in rows], dtype=np.float32).reshape(-1, 4),
        "kind": np.array([KINDS.index(v["kind"]) for _, v in rows], dtype=np.int64),
        "yaw": np.array([v["yaw"] for _, v in rows], dtype=np.float64),
        "size": np.array([v["size"] for _, v in rows], dtype=np.float64).reshape(-1, 3),
        "visible_fraction": np.array([v["visible_fraction"] for _, v in rows], dtype=np.float64),
    }
    path = shards.shard_path(folder, index)
    atomic_write_npz(path, arrays)
    return str(path)


def generate_dataset(root=None, n_frames: int = 64, seed: int = 0, workers: int = 2,
                     camera: WideAngleCamera | None = None, max_distance_m: float = 30.0,
                     progress: bool = True, poses: tuple[PoseRanges, str] | None = None,
                     visible_fraction: bool = True) -> Path:
    """Make (or reuse) at least ``n_frames`` frames; returns the data set's folder.

    ``poses = (PoseRanges(...), "seen" | "unseen")`` gives every frame its own camera from that set
    (:mod:`thesislib.traffic.poses`, notebook 07) instead of ``camera``; each shard stores the poses.
    ``visible_fraction=False`` skips the render of each vehicle alone that its visible fraction needs
    (stored as NaN; a sixth to a quarter of a frame's time), for notebooks that do not read it."""
    camera = camera or intersection_camera()
    if poses is not None:
        if not (isinstance(poses, tuple) and len(poses) == 2 and isinstance(poses[0], PoseRanges)):
            raise ValueError(f"poses must be a (PoseRanges, pose_set) pair, got {poses!r}")
        poses[0].bands("height_m", poses[1])  # checks the set's name
    for name, value, low in (("n_frames", n_frames, 0), ("seed", seed, 0), ("workers", workers, 1)):
        integer(name, value, low=low)
    if n_frames >= SEED_STRIDE:
        raise ValueError(f"n_frames must be below {SEED_STRIDE}, got {n_frames}")
    if not (isinstance(max_distance_m, (int, float)) and max_distance_m > 0):
        raise ValueError(f"max_distance_m must be a positive number, got {max_distance_m!r}")
    if not isinstance(visible_fraction, bool):
        raise ValueError(f"visible_fraction must be True or False, got {visible_fraction!r}")
    folder = dataset_folder(root or default_root(), int(seed), camera, float(max_distance_m), poses, visible_fraction)
    cam = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(camera).items()}
    with shards.locked(folder):  # another process making the same frames finishes first
        todo = shards.prepare(folder, n_frames, FRAMES_PER_SHARD)
        atomic_write_text(folder / "config.json", json.dumps({"seed": int(seed), "camera": cam,
                                                              "max_distance_m": float(max_distance_m),
                                                              "poses": _poses_dict(poses),
                                                              "visible_fraction": visible_fraction}, indent=2) + "\n")
        jobs = [(str(folder), k, int(seed), cam, float(max_distance_m), _poses_dict(poses), visible_fraction)
                for k in todo]
        shards.run(_make_shard, jobs, FRAMES_PER_SHARD, workers, "simulating intersections", "frame", progress,
                   folder=folder)
    return folder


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

        from .separation import closest_distances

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
