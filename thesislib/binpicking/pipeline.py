"""Notebook 03's detector and relationship runs, as one function each, so that notebook 09 (the
picking episodes) uses the very models notebook 03 trained and reports on, read from their caches.

- :func:`split_family` -- a family's images and labels with its training, validation and test
  slices (the last ``n_test`` scenes are the test scenes);
- :func:`chapter_detector` -- the one detector of all families (:func:`cached_detector`), its
  score threshold chosen on the training scenes held out from it, and what notebook 03 reports of it;
- :func:`family_records` -- a family's records for the relationship modules;
- :func:`relation_run` -- one seed of one relationship model on one family: trained with its
  learning curves, its decision thresholds chosen on the validation scenes, scored on the test
  scenes, and kept under ``root/relations/<key>/`` (weights and every number of the run), so a
  later build, or notebook 09, reads it instead of training again. ``key``
  (:func:`relation_key`) hashes the detector's key, the family's images and labels, the splits,
  the score threshold, the settings, the code that trains and scores (:mod:`thesislib.codehash`)
  and the torch version and device kind. A process that finds another one training the same run
  waits for it on the folder's lock, then reads it. A run trains on one thread
  (:func:`thesislib.parallel.single_thread`), whether or not others train beside it;
- :func:`train_side_by_side` -- calls that train and cache models (:func:`chapter_detector`,
  :func:`relation_run`), ``workers`` at a time (:func:`thesislib.parallel.run_jobs`), so that the
  notebook's loops then read every model from its cache.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
import torchvision
from torch.utils.data import ConcatDataset, Subset

from ..codehash import source_digest
from ..parallel import run_jobs, single_thread
from ..shards import locked
from .checkpoints import load_checkpoint, save_checkpoint
from .detector import (PRECISIONS, anchor_sizes_for, average_precision, choose_score_threshold, detect, feature_maps,
                       native_bf16)
from .detector_cache import DetectorSettings, cached_detector
from .relation_experiment import fragment_free_scores, held_out_scores, make_model, train_with_curves
from .relation_training import make_records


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


def detector_precision(choice: str, device) -> str:
    """``"bf16"`` or ``"fp32"`` as notebook 03's ``detector_precision`` asks; ``"auto"``: bfloat16
    where ``device`` computes it natively (:func:`~thesislib.binpicking.detector.native_bf16`), else float32."""
    if choice == "auto":
        return "bf16" if native_bf16(device) else "fp32"
    if choice not in PRECISIONS:
        raise ValueError(f"detector_precision must be auto or one of {', '.join(PRECISIONS)}; got {choice!r}")
    return choice


def chapter_detector(root, data: dict[str, dict], params: dict, channels: int, fragments: dict | None,
                     device, curve: bool = True) -> tuple[torch.nn.Module, dict]:
    """Notebook 03's detector for ``channels`` 3 (RGB) or 4 (RGB-D): trained on the training scenes
    of every family, except those held out from it (``params["detector_holdout"]``), read from its
    cache when it is there. ``params`` holds notebook 03's ``image_size``, ``detector_iterations``,
    ``detector_width``, ``detector_lr``, ``detector_holdout``, ``score_threshold`` and ``seed``.
    With ``curve``, the AP on the held-out scenes is measured at six points of training.

    Returns the detector on ``device`` and its summary: training seconds, cache key, curve,
    anchors, the ``score_threshold`` (given, or the best box F1 on the held-out scenes, or 0.5
    when none holds an object) and the box F1 that chose it."""
    fit, held = detector_slices(data, params["detector_holdout"])
    images = ConcatDataset([Subset(d["images"][:, :channels], fit[f]) for f, d in data.items()])  # views, no copy
    boxes = [d["labels"][k]["boxes"] for f, d in data.items() for k in fit[f]]
    ignore = [fragments[f][k] for f, d in data.items() for k in fit[f]] if fragments else None
    objects = boxes if ignore is None else [b[~i] for b, i in zip(boxes, ignore)]  # anchors for what it must find
    settings = DetectorSettings(image_size=params["image_size"], iterations=params["detector_iterations"],
                                in_channels=channels, width=params["detector_width"], lr=params["detector_lr"],
                                anchor_sizes=anchor_sizes_for(objects), seed=params["seed"],
                                precision=detector_precision(params["detector_precision"], device))
    held_ap = lambda model: {f: average_precision([l["boxes"] for l in d["labels"][held[f]]],
                                                  detect(model, d["images"][held[f], :channels]))["ap"] for f, d in data.items()}
    marks = np.linspace(0, params["detector_iterations"], 7).round().astype(int)[1:].tolist() if curve else []
    detector, info = cached_detector(root, images, boxes, settings, ignore, device=device, checkpoints=marks,
                                     evaluate=held_ap if curve else None)
    held_gt = [l["boxes"] for f, d in data.items() for l in d["labels"][held[f]]]
    held_det = [x for f, d in data.items() for x in detect(detector, d["images"][held[f], :channels])]
    chosen = choose_score_threshold(held_gt, held_det) if sum(map(len, held_gt)) else None
    given = params["score_threshold"]
    threshold = given if given is not None else chosen["threshold"] if chosen else 0.5
    return detector, {"seconds": info["seconds"], "cached": info["cached"], "key": info["key"], "curve": info["curve"],
                      "device": info["device"], "precision": settings.precision, "anchor_sizes": list(settings.anchor_sizes), "score_threshold": threshold,
                      "held_out_box_f1": chosen, "held_out_scenes": int(sum(s.stop - s.start for s in held.values())),
                      "ignored_objects": int(sum(m.sum() for m in ignore)) if ignore else 0,
                      "training_objects": int(sum(len(b) for b in boxes))}


def family_records(detector: torch.nn.Module, family: dict, score_threshold: float, folder=None) -> dict:
    """A family's ``{"train", "val", "test"}`` records as notebook 03 makes them: the detector's
    half-precision maps (memory-mapped under ``folder`` past 2 GB) and, for the held-out scenes,
    its boxes kept from ``score_threshold``."""
    maps = feature_maps(detector, family["images"], dtype=torch.float16, spill_bytes=2e9, folder=folder)
    out = {"train": make_records(maps[family["train"]], family["labels"][family["train"]])}
    for split in ("val", "test"):
        out[split] = make_records(maps[family[split]], family["labels"][family[split]],
                                  detect(detector, family["images"][family[split]]), score_threshold)
    return out


@dataclass(frozen=True)
class RelationSettings:
    """What shapes one relationship run besides its data (notebook 03's parameters)."""

    kind: str
    width: int
    margin: float
    iterations: int
    checkpoints: int
    imbalance: str
    seed: int


def relation_key(detector_key: str, family: dict, score_threshold: float, settings: RelationSettings,
                 fragments: list | None, device) -> str:
    """12 hex digits of the sha256 of everything a relationship run depends on (module doc)."""
    digest = hashlib.sha256(json.dumps({
        "detector": detector_key, "settings": asdict(settings), "score_threshold": float(score_threshold),
        "splits": [[family[s].start, family[s].stop] for s in ("train", "val", "test")], "scenes": len(family["labels"]),
        "torch": torch.__version__, "torchvision": torchvision.__version__, "device": torch.device(device).type,
    }, sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())
    digest.update(family["images"][:, :3].contiguous().numpy().tobytes())
    for k, label in enumerate(family["labels"]):
        digest.update(np.ascontiguousarray(label["boxes"], np.float32).tobytes() + b"|")
        digest.update(np.ascontiguousarray(label["edges"], np.int64).tobytes() + b"|")
        if fragments is not None:
            digest.update(np.ascontiguousarray(fragments[k], bool).tobytes() + b"|")
    return digest.hexdigest()[:12]


def _plain(value):
    """JSON-ready: arrays as lists, numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def relation_run(root, key: str, settings: RelationSettings, records: Callable[[], dict], image_size: int,
                 test_fragments: list | None, device, in_channels: int = 256) -> tuple[torch.nn.Module, dict]:
    """One relationship run (module doc): ``(model, out)``, from ``root/relations/<key>/`` when it
    is there and intact, else trained on ``device`` and kept. ``records()`` gives the family's
    ``{"train", "val", "test"}`` records; it is called only when the run must train.

    ``out`` holds the curves, ``final``, ``seconds``, ``pos_weight``, ``loss`` and ``held_out``:
    for ``"pred"`` and ``"gt"`` boxes the threshold chosen on the validation scenes, its
    validation F1, the test F1, the per-scene test ``counts`` (an array) and, with ground-truth
    boxes, the test AP; ``"pred_no_fragments"`` when ``test_fragments`` are known. ``out["cached"]``
    says whether it was read."""
    folder = Path(root) / "relations" / key
    with locked(folder):  # a process training the same run finishes first; this one then reads it
        fresh = lambda: make_model(settings.kind, settings.width, settings.margin, in_channels)
        model, info = load_checkpoint(folder, "model", fresh())
        if model is None:
            if info != "not trained yet":
                print(info)
            rec = records()
            torch.manual_seed(settings.seed)
            model = fresh()
            with single_thread():  # the same numbers whether or not another run trains beside it (thesislib.parallel)
                out = train_with_curves(model, rec["train"], rec["val"], image_size, settings.iterations,
                                        settings.checkpoints, settings.seed, settings.imbalance, progress=False,
                                        device=device)
                out["held_out"] = {boxes: held_out_scores(model, rec["val"], rec["test"], image_size, boxes)
                                   for boxes in ("pred", "gt")}
                if test_fragments is not None:  # the same model and threshold, the fragments left out of the test scenes
                    out["held_out"]["pred_no_fragments"] = fragment_free_scores(
                        model, rec["test"], image_size, out["held_out"]["pred"]["threshold"], test_fragments)
            info = save_checkpoint(folder, "model", model, {"settings": asdict(settings), "device": str(torch.device(device)),
                                                            "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                                            "out": _plain(out)})
            return model.to(device), {**out, "cached": False, "key": key}
        out = info["out"]
        for scores in out["held_out"].values():
            scores["counts"] = np.asarray(scores["counts"], dtype=np.int64).reshape(-1, 3)
        return model.to(device), {**out, "cached": True, "key": key}


def train_side_by_side(calls: Sequence[Callable[[], tuple]], workers: int, device) -> list[bool]:
    """Call each of ``calls`` -- functions such as :func:`chapter_detector` or :func:`relation_run`
    that return ``(model, info)`` and keep the model in a cache, ``info["cached"]`` saying whether
    it was read from there -- ``workers`` at a time, one thread each
    (:func:`thesislib.parallel.run_jobs`); returns those flags. Calling the same functions again
    then reads every model from its cache (the flags say which were trained just now)."""
    return run_jobs([lambda call=call: bool(call()[1]["cached"]) for call in calls], workers, device)
