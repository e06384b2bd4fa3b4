"""The detector's jobs of notebook 03 (:mod:`thesislib.jobs`): the one detector of all families,
the cross-fitting fold detectors, and what the relationship modules read of every scene (the
backbone's half-precision maps, the detector's boxes, the labels)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch.utils.data import ConcatDataset, Subset

from ...results import from_repo_root
from ..detection.detector import (PRECISIONS, anchor_sizes_for, average_precision, choose_score_threshold, detect,
                                  feature_maps, native_bf16)
from ..detection.detector_cache import DetectorSettings, cached_detector, load_cached
from ..relations.training import detection_records, make_records
from .data import _data_of, detector_slices, family_spec, fold_scenes, fragment_masks

NMS_CHOICES = (0.5, 0.6, 0.7)  # the box head's NMS IoU thresholds chosen among on held-out scenes


def set_nms(detector: torch.nn.Module, nms: float) -> torch.nn.Module:
    """The detector with its box head's non-maximum suppression at IoU ``nms`` (torchvision's
    default is 0.5): a prediction-time setting, so one set of trained weights serves every choice."""
    detector.roi_heads.nms_thresh = float(nms)
    return detector


def detector_precision(choice: str, device) -> str:
    """``"bf16"`` or ``"fp32"`` as notebook 03's ``detector_precision`` asks; ``"auto"``: bfloat16
    where ``device`` computes it natively (:func:`~thesislib.binpicking.detection.detector.native_bf16`), else float32."""
    if choice == "auto":
        return "bf16" if native_bf16(device) else "fp32"
    if choice not in PRECISIONS:
        raise ValueError(f"detector_precision must be auto or one of {', '.join(PRECISIONS)}; got {choice!r}")
    return choice


def _detector_settings(params: dict, channels: int, anchor_sizes, precision: str,
                       iterations: int | None = None) -> DetectorSettings:
    return DetectorSettings(image_size=params["image_size"], iterations=iterations or params["detector_iterations"],
                            in_channels=channels, width=params["detector_width"], lr=params["detector_lr"],
                            anchor_sizes=tuple(anchor_sizes), seed=params["seed"], precision=precision,
                            threads=params.get("detector_threads", 1))


def chapter_detector(root, data: dict[str, dict], params: dict, channels: int, fragments: dict | None,
                     device, curve: bool = True, fold: tuple[int, int] | None = None) -> tuple[torch.nn.Module, dict]:
    """Notebook 03's detector for ``channels`` 3 (RGB) or 4 (RGB-D): trained on the training scenes
    of every family, except those held out from it (``params["detector_holdout"]``), read from its
    cache when it is there. ``params`` holds notebook 03's ``image_size``, ``detector_iterations``,
    ``detector_width``, ``detector_lr``, ``detector_holdout``, ``detector_nms``,
    ``score_threshold`` and ``seed``. With ``curve``, the AP on the held-out scenes is measured at
    six points of training. With ``fold`` = ``(k, folds)``, a cross-fitting detector: trained for
    ``params["fold_iterations"]`` on the detector's training scenes outside fold ``k``
    (:func:`fold_scenes`), with the headline's anchors, whose boxes it then gives the relationship
    modules to learn from.

    Returns the detector on ``device`` and its summary: training seconds, cache key, curve,
    anchors, the box head's ``nms`` (given, or the best mean AP over the families on the held-out
    scenes among :data:`NMS_CHOICES`, with ``nms_ap``, the AP of each choice), the held-out
    ``held_out_ap``, the ``score_threshold`` (given, or the best box F1 on the held-out scenes, or 0.5
    when none holds an object) and the box F1 that chose it."""
    fit, held = detector_slices(data, params["detector_holdout"])
    # anchors for what it must find: sized on all the detector's training scenes, a fold detector's too (its
    # settings are the headline's; four box sizes are the one thing it takes from its own fold's labels)
    objects = [d["labels"][k]["boxes"][~fragments[f][k]] if fragments else d["labels"][k]["boxes"]
               for f, d in data.items() for k in fit[f]]
    if fold is not None:
        fit = {f: [i for i in r if i not in set(fold_scenes(r, *fold))] for f, r in fit.items()}
    images = ConcatDataset([Subset(d["images"][:, :channels], fit[f]) for f, d in data.items()])  # views, no copy
    boxes = [d["labels"][k]["boxes"] for f, d in data.items() for k in fit[f]]
    ignore = [fragments[f][k] for f, d in data.items() for k in fit[f]] if fragments else None
    settings = _detector_settings(params, channels, anchor_sizes_for(objects),
                                  detector_precision(params["detector_precision"], device),
                                  params["fold_iterations"] if fold is not None else None)
    truth = {f: [l["boxes"] for l in d["labels"][held[f]]] for f, d in data.items()}
    held_ap = lambda model: {f: average_precision(truth[f], detect(model, d["images"][held[f], :channels]))["ap"]
                             for f, d in data.items()}
    marks = np.linspace(0, settings.iterations, 7).round().astype(int)[1:].tolist() if curve else []
    detector, info = cached_detector(root, images, boxes, settings, ignore, device=device, checkpoints=marks,
                                     evaluate=held_ap if curve else None)
    nms_ap = {}
    for nms in NMS_CHOICES if params["detector_nms"] is None else ():
        nms_ap[nms] = held_ap(set_nms(detector, nms))
    # the mean over the families whose held-out scenes hold an object (AP is NaN elsewhere); all NaN: 0.5
    scored = {nms: np.mean([v for v in ap.values() if np.isfinite(v)] or [-1.0]) for nms, ap in nms_ap.items()}
    nms = params["detector_nms"] if params["detector_nms"] is not None else max(scored, key=lambda n: (scored[n], -n))
    set_nms(detector, nms)
    held_det = [x for f, d in data.items() for x in detect(detector, d["images"][held[f], :channels])]
    held_gt = [b for f in data for b in truth[f]]
    chosen = choose_score_threshold(held_gt, held_det) if sum(map(len, held_gt)) else None
    given = params["score_threshold"]
    threshold = given if given is not None else chosen["threshold"] if chosen else 0.5
    return detector, {"seconds": info["seconds"], "cached": info["cached"], "key": info["key"], "curve": info["curve"],
                      "device": info["device"], "precision": settings.precision, "iterations": settings.iterations,
                      "anchor_sizes": list(settings.anchor_sizes), "nms": float(nms),
                      "nms_ap": {str(n): ap for n, ap in nms_ap.items()},
                      "held_out_ap": average_precision(held_gt, held_det)["ap"] if held_gt else None,
                      "score_threshold": threshold,
                      "held_out_box_f1": chosen, "held_out_scenes": int(sum(s.stop - s.start for s in held.values())),
                      "ignored_objects": int(sum(m.sum() for m in ignore)) if ignore else 0,
                      "training_scenes": int(sum(len(r) for r in fit.values())),
                      "training_objects": int(sum(len(b) for b in boxes))}


DETECTOR_PARAMS = ("image_size", "detector_iterations", "detector_width", "detector_lr", "detector_precision",
                   "detector_threads", "detector_holdout", "detector_nms", "fragment_pixels", "score_threshold", "seed",
                   "device")


def detector_spec(params: dict, channels: int, data_dir) -> dict:
    """The spec of :func:`detector_job` from notebook 03's resolved ``params``."""
    if channels not in (3, 4):
        raise ValueError(f"channels must be 3 (RGB) or 4 (RGB-D), got {channels!r}")
    return {"families": [family_spec(params, f, data_dir) for f in params["families"].split(",")],
            "channels": channels, **{k: params[k] for k in DETECTOR_PARAMS}}


def fold_detector_specs(params: dict, data_dir) -> list[dict]:
    """The specs of :func:`fold_detector_job`, one per fold of ``params["detector_folds"]`` (RGB)."""
    base = detector_spec(params, 3, data_dir) | {"detector_threads": 1}  # side by side, one thread each
    return [base | {"fold": k, "folds": int(params["detector_folds"]), "fold_iterations": int(params["fold_iterations"])}
            for k in range(params["detector_folds"])]


def detector_of(spec: dict, device, data: dict | None = None, curve: bool = False) -> tuple[torch.nn.Module, dict]:
    """The detector a :func:`detector_spec` (or a :func:`fold_detector_specs` spec) names, on
    ``device``, and its summary (:func:`chapter_detector`): read from its cache, trained there first
    if missing."""
    data = data if data is not None else _data_of(spec)
    fragments = fragment_masks(data, spec["fragment_pixels"], spec["image_size"])
    fold = (spec["fold"], spec["folds"]) if "fold" in spec else None
    return chapter_detector(from_repo_root(spec["families"][0]["data_dir"]), data, spec, spec["channels"], fragments, device,
                            curve=curve, fold=fold)


def trained_detector(spec: dict, info: dict, device) -> torch.nn.Module:
    """The detector that the detector job of ``spec`` trained, read from its cache folder by the key
    the job recorded in ``info`` (its output's ``info``): the very weights whose maps and boxes the
    relationship modules learned from, whatever device reads them (a detector trained on a GPU is
    not trained again on a CPU). ``FileNotFoundError`` when the cache folder is gone."""
    folder = from_repo_root(spec["families"][0]["data_dir"]) / "detectors" / info["key"]
    settings = _detector_settings(spec, spec["channels"], info["anchor_sizes"], info["precision"], info.get("iterations"))
    model, why = load_cached(folder, settings)
    if model is None:
        raise FileNotFoundError(f"{folder}: {why}; delete the detector job's folder and run notebook 03 again")
    return set_nms(model, info.get("nms", 0.5)).to(device).eval()


def _label_values(label: dict) -> dict:
    keep = ("boxes", "edges", "tags", "physical_edges", "visible_pixels", "image_id")
    return {k: label.get(k) for k in keep}


def _found_arrays(prefix: str, found: list) -> dict:
    """``(boxes, scores)`` of several scenes as three flat arrays: ``<prefix>boxes``,
    ``<prefix>scores`` (concatenated) and ``<prefix>counts`` (detections per scene)."""
    return {f"{prefix}boxes": np.concatenate([b for b, _ in found] or [np.zeros((0, 4), np.float32)]),
            f"{prefix}scores": np.concatenate([s for _, s in found] or [np.zeros(0, np.float32)]),
            f"{prefix}counts": np.array([len(b) for b, _ in found], np.int64)}


def _found_of(output: dict, prefix: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """The per-scene ``(boxes, scores)`` that :func:`_found_arrays` flattened."""
    ends = np.cumsum(output[f"{prefix}counts"])
    return list(zip(np.split(np.asarray(output[f"{prefix}boxes"]), ends[:-1]),
                    np.split(np.asarray(output[f"{prefix}scores"]), ends[:-1])))


def detector_job(spec: dict) -> dict:
    """One detector (module doc) and its records of every family: ``maps_<family>`` (float16,
    every scene), ``<family>_boxes``, ``<family>_scores``, ``<family>_counts`` (the detections
    of the validation then the test scenes, concatenated, with the number per scene), the same
    with ``held_`` in front for the training scenes held out from the detector, and the values
    ``info`` (:func:`chapter_detector`'s summary) and ``labels`` (per family, the labels the
    relationship modules and their scores read)."""
    from ...reproducibility import choose_device

    device = choose_device(spec["device"])
    data = _data_of(spec)
    detector, info = detector_of(spec, device, data, curve=True)
    channels, out = spec["channels"], {"info": info, "labels": {}, "splits": {}}
    folder = from_repo_root(spec["families"][0]["data_dir"])
    _, held = detector_slices(data, spec["detector_holdout"])
    for family, d in data.items():
        maps = feature_maps(detector, d["images"][:, :channels], dtype=torch.float16, spill_bytes=2e9, folder=folder)
        out[f"maps_{family}"] = maps.cpu().numpy()
        out |= _found_arrays(f"{family}_", detect(detector, d["images"][d["val"].start:, :channels]))
        out |= _found_arrays(f"held_{family}_", detect(detector, d["images"][held[family], :channels]))
        out["labels"][family] = [_label_values(l) for l in d["labels"]]
        out["splits"][family] = [d["train"].stop, d["val"].stop, len(d["labels"])]
    return out


def fold_detector_job(spec: dict) -> dict:
    """One cross-fitting detector (a spec of :func:`fold_detector_specs`): trained on the
    detector's training scenes outside its fold, with its own NMS and score threshold chosen on the
    held-out training scenes as the headline detector's are, and its detections on the scenes of
    its fold, which it never saw: ``scenes_<family>`` (their indices) and ``<family>_boxes``,
    ``<family>_scores``, ``<family>_counts``; the value ``info`` (:func:`chapter_detector`'s summary)."""
    from ...reproducibility import choose_device

    device = choose_device(spec["device"])
    data = _data_of(spec)
    detector, info = detector_of(spec, device, data, curve=False)
    fit, _ = detector_slices(data, spec["detector_holdout"])
    out = {"info": info}
    for family, d in data.items():
        scenes = fold_scenes(fit[family], spec["fold"], spec["folds"])
        out[f"scenes_{family}"] = np.array(scenes, np.int64)
        out |= _found_arrays(f"{family}_", detect(detector, d["images"][scenes, :spec["channels"]]))
    return out


def _labels(values: list[dict]) -> list[dict]:
    """Labels read back from a job's JSON: arrays again."""
    out = []
    for v in values:
        physical, visible = v["physical_edges"], v["visible_pixels"]
        out.append({"boxes": np.asarray(v["boxes"], np.float32).reshape(-1, 4),
                    "edges": np.asarray(v["edges"], np.int64).reshape(-1, 2), "tags": v["tags"] or {},
                    "physical_edges": None if physical is None else np.asarray(physical, np.int64).reshape(-1, 2),
                    "visible_pixels": None if visible is None else np.asarray(visible, np.float64),
                    "image_id": v["image_id"]})
    return out


def records_of(output: dict, family: str, score_threshold: float | None = None) -> dict[str, Any]:
    """A family's records from a :func:`detector_job`'s output: ``{"train", "val", "test"}`` lists of
    :class:`~thesislib.binpicking.relations.training.SceneRecord` (the held-out ones with the
    detector's boxes kept from ``score_threshold``, by default the detector's own, the box-F1 rule's
    or the given one), ``"detections"`` (``{"val", "test"}``: the ``(boxes, scores)`` of each scene),
    ``"labels"``, the slices ``"slices"`` and the ``"score_threshold"`` the boxes were kept from."""
    n_train, n_val, n = output["splits"][family]
    labels = _labels(output["labels"][family])
    threshold = float(output["info"]["score_threshold"] if score_threshold is None else score_threshold)
    maps = torch.from_numpy(np.asarray(output[f"maps_{family}"]))
    found = _found_of(output, f"{family}_")
    slices = {"train": slice(0, n_train), "val": slice(n_train, n_val), "test": slice(n_val, n)}
    detections = {"val": found[:n_val - n_train], "test": found[n_val - n_train:]}
    out = {"train": make_records(maps[slices["train"]], labels[slices["train"]])}
    for split in ("val", "test"):
        out[split] = make_records(maps[slices[split]], labels[slices[split]], detections[split], threshold)
    return out | {"detections": detections, "labels": labels, "slices": slices, "score_threshold": threshold}


def records_at(records: dict, score_threshold: float) -> dict[str, Any]:
    """A family's :func:`records_of` with the validation and test scenes' detector boxes kept again
    from ``score_threshold`` (the training scenes keep their ground-truth boxes): what
    :func:`records_of` gives at that threshold, without reading the detector job again."""
    from ..relations.training import with_detections

    return records | {split: with_detections(records[split], records["detections"][split], score_threshold)
                      for split in ("val", "test")} | {"score_threshold": float(score_threshold)}


def detected_training_records(output: dict, folds: list[dict], family: str,
                              score_threshold: float | None = None) -> list:
    """The training scenes of ``family`` as the detector sees them (cross-fitted): each scene's
    boxes are those of a detector that never trained on it -- a :func:`fold_detector_job` of
    ``folds`` for the detector's training scenes, the headline detector (``output``, a
    :func:`detector_job`'s) for the scenes held out from it -- kept from ``score_threshold`` when it
    is given (the threshold the test scenes' boxes are kept from, so that the training boxes look
    like the test boxes), else from that detector's own score threshold, on the headline detector's
    maps (the ones the modules crop at test time), and labelled by
    :func:`~thesislib.binpicking.relations.training.detection_records`."""
    n_train = output["splits"][family][0]
    labels = _labels(output["labels"][family])[:n_train]
    maps = torch.from_numpy(np.asarray(output[f"maps_{family}"]))
    found, kept = [None] * n_train, [None] * n_train
    held = _found_of(output, f"held_{family}_")
    own = lambda info: info["score_threshold"] if score_threshold is None else score_threshold
    for k, f in zip(range(n_train - len(held), n_train), held):
        found[k], kept[k] = f, own(output["info"])
    for fold in folds:
        for k, f in zip(fold[f"scenes_{family}"].tolist(), _found_of(fold, f"{family}_")):
            found[k], kept[k] = f, own(fold["info"])
    missing = [k for k, f in enumerate(found) if f is None]
    if missing:
        raise ValueError(f"{len(missing)} training scenes of {family} have no cross-fitted detections (first {missing[0]})")
    records = [make_records(maps[k:k + 1], labels[k:k + 1], [found[k]], kept[k])[0] for k in range(n_train)]
    return detection_records(records)


def fragments_in_test(records: dict, fragment_pixels: float, image_size: int) -> list | None:
    """Per test scene, which objects are fragments (fewer visible pixels than ``fragment_pixels``
    at 256 x 256); ``None`` when the source does not know its objects' visible pixels."""
    masks = fragment_masks({"test": {"labels": records["labels"][records["slices"]["test"]]}}, fragment_pixels,
                           image_size)
    return None if masks is None else masks["test"]


def plan_detectors(params: dict, data_dir, depth: bool) -> dict:
    """The headline detector jobs, ``{"rgb": Job}`` and, with ``depth``, ``"rgbd"`` (4 channels)."""
    from ...jobs import Job

    channels = {"rgb": 3} | ({"rgbd": 4} if depth else {})
    return {variant: Job(detector_job, detector_spec(params, c, data_dir)) for variant, c in channels.items()}


def plan_fold_detectors(params: dict, data_dir) -> list:
    """The cross-fitting detectors' jobs, one per fold (:func:`fold_detector_job`)."""
    from ...jobs import Job

    return [Job(fold_detector_job, spec) for spec in fold_detector_specs(params, data_dir)]
