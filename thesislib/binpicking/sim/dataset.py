"""Data sets of simulated scenes: written in shards, atomically and resumably, read by a torch
``Dataset``.

A data set lives in ``<root>/<family>-<key>/`` where ``key`` hashes everything that defines its
scenes: the :class:`~thesislib.binpicking.sim.scenes.SceneConfig`, the base seed, the PyBullet version
and the source of every thesislib module the simulator imports (:mod:`thesislib.codehash`). A changed configuration or simulator therefore never reuses old
files. Scene ``k`` is ``simulate_scene(seed * 1_000_000 + k)``; shards hold ``SHARD_SIZE``
consecutive scenes and are written to a temporary name, then renamed, so an interrupted run
leaves only whole shards, which the next run keeps.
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
from ...codehash import source_digest
from ...results import atomic_write_npz, atomic_write_text, repo_root
from .scenes import Scene, SceneConfig, simulate_scene

SHARD_SIZE = 8
SEED_STRIDE = 1_000_000


def default_root() -> Path:
    return repo_root() / "data" / "binpicking"


def dataset_key(config: SceneConfig, seed: int) -> str:
    digest = hashlib.sha256(json.dumps({"config": asdict(config), "seed": seed, "shard_size": SHARD_SIZE,
                                        "pybullet": metadata.version("pybullet")}, sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())  # every thesislib module the generator runs
    return digest.hexdigest()[:12]


def dataset_folder(root, config: SceneConfig, seed: int) -> Path:
    return Path(root) / f"{config.family}-{dataset_key(config, seed)}"


def _json_bytes(value) -> np.ndarray:
    return np.frombuffer(json.dumps(value).encode(), dtype=np.uint8)


def pack_scenes(scenes: list[Scene]) -> dict[str, np.ndarray]:
    """Arrays of several scenes, concatenated with per-scene counts; masks bit-packed."""
    n = np.array([s.n for s in scenes], dtype=np.int64)
    e = np.array([len(s.edges) for s in scenes], dtype=np.int64)
    size = scenes[0].rgb.shape[0]
    cat = lambda key, shape: np.concatenate([getattr(s, key).reshape(shape) for s in scenes]) if scenes else None
    out = {
        "n_objects": n, "n_edges": e, "seeds": np.array([s.seed for s in scenes], dtype=np.int64),
        "image_size": np.array(size),
        "rgb": np.stack([s.rgb for s in scenes]),
        "depth": np.stack([s.depth for s in scenes]).astype(np.float32),
        "visible_masks": np.packbits(cat("visible_masks", (-1, size, size)), axis=-1),
        "amodal_masks": np.packbits(cat("amodal_masks", (-1, size, size)), axis=-1),
        "boxes": cat("boxes", (-1, 4)), "amodal_boxes": cat("amodal_boxes", (-1, 4)),
        "edges": cat("edges", (-1, 2)),
        "occlusion_pixels": np.concatenate([s.occlusion_pixels.ravel() for s in scenes]),
        "depth_gap": np.concatenate([s.depth_gap.ravel() for s in scenes]),
        "meta": _json_bytes([{"kinds": s.kinds, "tags": s.tags, "camera": s.camera, "family": s.family,
                              "physical_edges": None if s.physical_edges is None else s.physical_edges.tolist()}
                             for s in scenes]),
    }
    return out


def _make_shard(job) -> str:
    folder, index, seed, config_dict = job
    config = SceneConfig(**config_dict)
    seeds = [seed * SEED_STRIDE + index * SHARD_SIZE + k for k in range(SHARD_SIZE)]
    scenes = [simulate_scene(s, config=config) for s in seeds]
    path = shards.shard_path(folder, index)
    atomic_write_npz(path, pack_scenes(scenes))
    return str(path)


def generate_dataset(root=None, n_scenes: int = 64, seed: int = 0, family: str = "bin", workers: int = 2,
                     config: SceneConfig | None = None, progress: bool = True) -> Path:
    """Make (or reuse) a data set of at least ``n_scenes`` scenes and return its folder.

    Whole shards already on disk are reused; missing ones are simulated by ``workers`` processes.
    """
    config = config or SceneConfig(family=family)
    integer("n_scenes", n_scenes, low=0)
    integer("seed", seed, low=0)
    integer("workers", workers, low=1, high=64)
    if n_scenes >= SEED_STRIDE:
        raise ValueError(f"n_scenes must be below {SEED_STRIDE}, got {n_scenes}")
    folder = dataset_folder(root or default_root(), config, int(seed))
    with shards.locked(folder):  # another process making the same data set finishes first
        todo = shards.prepare(folder, n_scenes, SHARD_SIZE)
        atomic_write_text(folder / "config.json", json.dumps({"config": asdict(config), "seed": int(seed),
                                                              "shard_size": SHARD_SIZE}, indent=2) + "\n")
        jobs = [(str(folder), k, int(seed), asdict(config)) for k in todo]
        shards.run(_make_shard, jobs, SHARD_SIZE, workers, f"simulating {config.family} scenes", "scene", progress,
                   folder=folder)
    return folder


REMAKE = "thesislib.binpicking.generate_dataset (notebook 02, or 03, which calls it)"


class _LazyShard:
    """The arrays of one shard, each read from disk the first time it is asked for (the shard's
    size is checked against the folder's manifest first)."""

    def __init__(self, path: Path):
        self.path = shards.checked(path, REMAKE)
        self._arrays: dict[str, object] = {}

    def __getitem__(self, key: str):
        if key not in self._arrays:
            value = shards.load(self.path, REMAKE, keys=[key])[key]
            self._arrays[key] = json.loads(value.tobytes().decode()) if key == "meta" else value
        return self._arrays[key]


class BinSceneDataset:
    """A torch ``Dataset`` over the first ``n_scenes`` scenes of a data set folder.

    Each item is a dict: ``image`` (3, H, W) float32 in [0, 1], ``depth`` (H, W), ``boxes`` and
    ``amodal_boxes`` (N, 4) float32, ``edges`` (E, 2) int64, ``visible_masks`` and
    ``amodal_masks`` (N, H, W) bool, ``occlusion_pixels`` (N, N), ``tags``, ``kinds``, ``seed``.
    """

    def __init__(self, folder, n_scenes: int | None = None):
        self.folder = Path(folder)
        files = sorted(self.folder.glob("shard-*.npz"))
        if not files:
            raise ValueError(f"folder {self.folder} holds no shards; run generate_dataset first")
        expected = [self.folder / f"shard-{k:05d}.npz" for k in range(len(files))]
        if files != expected:
            raise ValueError(f"folder {self.folder} has missing shards; run generate_dataset again to complete it")
        total = len(files) * SHARD_SIZE
        self.n = total if n_scenes is None else int(n_scenes)
        if not 0 <= self.n <= total:
            raise ValueError(f"n_scenes must be in [0, {total}] for {self.folder}, got {n_scenes!r}")
        self._cache: tuple[int, _LazyShard] | None = None

    def __len__(self) -> int:
        return self.n

    def _shard(self, k: int) -> "_LazyShard":
        if self._cache is None or self._cache[0] != k:
            self._cache = (k, _LazyShard(self.folder / f"shard-{k:05d}.npz"))
        return self._cache[1]

    def scene_arrays(self, index: int, light: bool = False) -> dict:
        """The numpy arrays of one scene (no torch). ``light`` leaves out the image, the depth and
        the masks (the labels and tags only), which reads and keeps far less."""
        if not 0 <= index < self.n:
            raise IndexError(f"index {index} out of range for a data set of {self.n} scenes")
        d = self._shard(index // SHARD_SIZE)
        k = index % SHARD_SIZE
        n, e = d["n_objects"], d["n_edges"]
        o0, o1 = int(n[:k].sum()), int(n[: k + 1].sum())
        e0, e1 = int(e[:k].sum()), int(e[: k + 1].sum())
        p0 = int((n[:k] ** 2).sum())
        nk = int(n[k])
        meta = d["meta"][k]
        out = {
            "seed": int(d["seeds"][k]), "boxes": d["boxes"][o0:o1], "amodal_boxes": d["amodal_boxes"][o0:o1],
            "edges": d["edges"][e0:e1],
            "occlusion_pixels": d["occlusion_pixels"][p0:p0 + nk * nk].reshape(nk, nk),
            "depth_gap": d["depth_gap"][p0:p0 + nk * nk].reshape(nk, nk),
            "kinds": meta["kinds"], "tags": meta["tags"], "camera": meta["camera"],
            "physical_edges": None if meta["physical_edges"] is None else np.asarray(meta["physical_edges"], np.int64).reshape(-1, 2),
        }
        if not light:
            size = int(d["image_size"])
            unpack = lambda key: np.unpackbits(d[key][o0:o1], axis=-1, count=size).astype(bool)
            out.update(rgb=d["rgb"][k], depth=d["depth"][k], visible_masks=unpack("visible_masks"),
                       amodal_masks=unpack("amodal_masks"))
        return out

    def __getitem__(self, index: int) -> dict:
        import torch

        a = self.scene_arrays(index)
        item = {key: torch.from_numpy(np.ascontiguousarray(a[key])) for key in
                ("depth", "boxes", "amodal_boxes", "edges", "visible_masks", "amodal_masks", "occlusion_pixels")}
        item["image"] = torch.from_numpy(a["rgb"]).permute(2, 0, 1).float() / 255.0
        item.update(seed=a["seed"], tags=a["tags"], kinds=a["kinds"])
        return item
