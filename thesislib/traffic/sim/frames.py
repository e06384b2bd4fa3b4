"""Simulated intersection frames, written in shards (notebooks 06 and 07; thesis Sections 4.1-4.2).

Frames are simulated in shards of ``FRAMES_PER_SHARD``, written atomically (temporary name, then
rename) in ``<root>/<key>/``, where ``key`` hashes the settings, the seed, the PyBullet version and
the source of every thesislib module the simulator imports (the camera included;
:mod:`thesislib.codehash`), and the pose module's only for frames of moving cameras (notebook 07),
so that neither an edit to notebook 07's poses nor one to the pairs' reader
(:mod:`thesislib.traffic.dataset`) remakes notebook 06's frames; a changed setting never reuses old
files and an interrupted run resumes from its whole shards. Frame ``k`` is
``simulate_frame(seed * 1_000_000 + k)``. Each shard keeps the images (so that crops can follow
noisy boxes at training time) and, for every detected vehicle, its ground truth.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from importlib import metadata
from pathlib import Path

import numpy as np

from ...arguments import integer
from ... import shards
from ...camera import WideAngleCamera
from ...codehash import source_digest
from ...results import atomic_write_npz, atomic_write_text, repo_root
from .pose_vectors import camera_from_vector, pose_vector  # noqa: F401 (the pairs' reader takes the first from here)
from .scene import VEHICLE_KINDS, intersection_camera, simulate_frame

FRAMES_PER_SHARD = 8
SEED_STRIDE = 1_000_000
KINDS = tuple(VEHICLE_KINDS)


def default_root() -> Path:
    return repo_root() / "data" / "traffic"


def _poses_dict(poses):
    return None if poses is None else {"ranges": asdict(poses[0]), "set": poses[1]}


def dataset_folder(root, seed: int, camera: WideAngleCamera, max_distance_m: float,
                   poses: tuple | None = None, visible_fraction: bool = True) -> Path:
    """The folder of the frames these settings make, named by a hash of them and of the generator's
    code; ``poses``, a ``(PoseRanges, pose_set)`` pair for moving cameras, adds the pose module's."""
    cam = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(camera).items()}
    settings = {"seed": seed, "camera": cam, "max_distance_m": max_distance_m, "per_shard": FRAMES_PER_SHARD,
                "pybullet": metadata.version("pybullet")}
    if poses is not None:  # frames of moving cameras: the pose ranges and the set are part of the key
        settings["poses"] = _poses_dict(poses)
    if not visible_fraction:  # frames without it are another data set
        settings["visible_fraction"] = False
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())  # every thesislib module the generator runs
    if poses is not None:  # and the pose sets' module, which makes the cameras of these frames only
        digest.update(source_digest(f"{__package__}.poses").encode())
    return Path(root) / f"frames-{digest.hexdigest()[:12]}"


def _make_shard(job) -> str:
    folder, index, seed, camera_dict, max_distance_m, poses, visible_fraction = job
    seeds = [seed * SEED_STRIDE + index * FRAMES_PER_SHARD + k for k in range(FRAMES_PER_SHARD)]
    if poses is None:
        cameras = [WideAngleCamera(**camera_dict)] * len(seeds)
    else:
        from .poses import PoseRanges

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
                     progress: bool = True, poses: tuple | None = None,
                     visible_fraction: bool = True) -> Path:
    """Make (or reuse) at least ``n_frames`` frames; returns the data set's folder.

    ``poses = (PoseRanges(...), "seen" | "unseen")`` gives every frame its own camera from that set
    (:mod:`thesislib.traffic.sim.poses`, notebook 07) instead of ``camera``; each shard stores the poses.
    ``visible_fraction=False`` skips the render of each vehicle alone that its visible fraction needs
    (stored as NaN; a sixth to a quarter of a frame's time), for notebooks that do not read it."""
    camera = camera or intersection_camera()
    if poses is not None:
        from .poses import PoseRanges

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
