"""Notebook 03's data: a family's scenes split into training, validation and test scenes, the
detector's held-out and cross-fitting slices, the objects too fragmented to count, and the specs
that name a family's data set."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from ...results import from_repo_root
from ..relations.protocol import load_scenes
from ..sources import real_splits, to_tensors


def split_family(images: torch.Tensor, labels: list[dict], n_train: int, n_val: int) -> dict:
    """``{"images", "labels", "train", "val", "test"}``: the slices in scene order."""
    return {"images": images, "labels": labels, "train": slice(0, n_train), "val": slice(n_train, n_train + n_val),
            "test": slice(n_train + n_val, None)}


def fragment_masks(data: dict[str, dict], fragment_pixels: float, image_size: int) -> dict[str, list] | None:
    """Per family and scene, which objects show fewer than ``fragment_pixels`` (given at 256 x 256)
    visible pixels; ``None`` when a source does not know its objects' visible pixels."""
    px = fragment_pixels * (image_size / 256) ** 2
    masks = {f: [None if l["visible_pixels"] is None else l["visible_pixels"] < px for l in d["labels"]]
             for f, d in data.items()}
    return masks if all(m is not None for ms in masks.values() for m in ms) else None


def detector_slices(data: dict[str, dict], holdout: int) -> tuple[dict[str, range], dict[str, slice]]:
    """The detector's training scenes and the training scenes held out from it (its curve and
    score threshold), per family: the last ``holdout`` training scenes, keeping at least one."""
    hold = {f: max(0, min(holdout, d["train"].stop - 1)) for f, d in data.items()}
    return ({f: range(0, d["train"].stop - hold[f]) for f, d in data.items()},
            {f: slice(d["train"].stop - hold[f], d["train"].stop) for f, d in data.items()})


def fold_scenes(fit: range, fold: int, folds: int) -> list[int]:
    """The detector's training scenes of cross-fitting fold ``fold`` of ``folds``: every
    ``folds``-th scene of ``fit``, from the ``fold``-th (interleaved, so that each fold spans the
    data set's seeds)."""
    return [i for i in fit if i % folds == fold]


def cross_fits(data: dict[str, dict], params: dict) -> bool:
    """Whether every family holds enough detector training scenes for ``params["detector_folds"]``
    folds (at least one per fold, so that each fold detector trains on some scene); a small real
    data set may not."""
    fit, _ = detector_slices(data, params["detector_holdout"])
    return all(len(r) >= params["detector_folds"] for r in fit.values())


def family_spec(params: dict, family: str, data_dir) -> dict:
    """What names one family's data set in a job's spec: the source (``simulated``, ``vmrd``,
    ``coco`` and its root), the cache folder, the scene counts and splits, the image size, the seed."""
    from ...jobs import relative

    return {"family": family, "source": params.get("data_source", "simulated"), "root": params.get("data_root"),
            "data_dir": relative(data_dir), "n_scenes": int(params["n_scenes"]), "n_val": int(params["n_val"]),
            "n_test": int(params["n_test"]), "image_size": int(params["image_size"]), "seed": int(params["seed"])}


def load_family(spec: dict, depth: bool = False, workers: int = 1) -> dict:
    """The data set a :func:`family_spec` names, as :func:`split_family` gives it, plus
    ``"skipped"``: the ``(image_id, reason)`` of images a real source left out (read from the
    simulator's cache, made there with ``workers`` processes if missing)."""
    n_train = spec["n_scenes"] - spec["n_val"] - spec["n_test"]
    if spec["source"] == "simulated":
        images, labels = load_scenes(from_repo_root(spec["data_dir"]), spec["family"], spec["n_scenes"], spec["image_size"],
                                     spec["seed"], workers, depth=depth)
        n_val, skipped = spec["n_val"], []
    else:
        train, val, test, skipped = real_splits(spec["source"], Path(spec["root"]), n_train, spec["n_val"],
                                                spec["n_test"])
        images, labels = to_tensors(train + val + test, spec["image_size"])
        n_train, n_val = len(train), len(val)
    return split_family(images, labels, n_train, n_val) | {"skipped": skipped}


def _data_of(spec: dict, workers: int = 1) -> dict[str, dict]:
    return {s["family"]: load_family(s, depth=spec["channels"] == 4, workers=workers) for s in spec["families"]}


def data_summary(family: dict, seconds: float) -> dict:
    """A family's splits, objects and edges per scene and the share of ordered pairs that are edges."""
    n_obj = np.array([len(l["boxes"]) for l in family["labels"]])
    n_edges = np.array([len(l["edges"]) for l in family["labels"]])
    return {"train_scenes": family["train"].stop, "val_scenes": family["val"].stop - family["val"].start,
            "test_scenes": len(family["labels"]) - family["test"].start,
            "objects_per_scene": float(n_obj.mean()), "edges_per_scene": float(n_edges.mean()),
            "edge_density": float(n_edges.sum() / max(1, (n_obj * (n_obj - 1)).sum())), "seconds": round(seconds, 1),
            "skipped_images": [i for i, _ in family["skipped"]]}


def load_families(params: dict, families: Sequence[str], data_dir, depth: bool = False) -> tuple[dict, dict]:
    """Each family's data (:func:`load_family`, made if missing, else read from the cache under
    ``data_dir``) and ``metrics["data"]`` (:func:`data_summary`), naming every image a real source
    left out."""
    data, summary = {}, {}
    for family in families:
        start = time.perf_counter()
        data[family] = load_family(family_spec(params, family, data_dir), depth=depth, workers=params["workers"])
        for image_id, reason in data[family]["skipped"]:
            print(f"left out image {image_id}: {reason}")
        summary[family] = data_summary(data[family], time.perf_counter() - start)
    return data, summary
