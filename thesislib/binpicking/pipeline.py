"""Notebook 03's experiment as jobs (:mod:`thesislib.jobs`), shared with notebook 09, which
picks with the very models notebook 03 trained and reports on.

Three kinds of job, each a module-level function of a small JSON spec whose content key names its
output folder under ``<data_dir>/jobs/`` (so a later build, notebook 09, or a cluster node reads a
finished job instead of running it again):

- :func:`detector_job` -- the one detector of all families for ``channels`` 3 (RGB) or 4 (RGB-D),
  trained (or read from its own cache, :func:`chapter_detector`) with its score threshold, and what
  the relationship modules see of every scene of every family: the backbone's half-precision maps,
  the detector's boxes on the validation and test scenes, and the labels;
- :func:`relation_job` -- one seed of one relationship model variant (:class:`RelationSettings`:
  the baseline or the GN with the ablation's switches) on one family of a detector job's records:
  trained with ground-truth boxes (with learning curves when ``checkpoints`` > 0), its decision
  thresholds chosen on the validation scenes, scored on the test scenes with both kinds of box.
  Notebook 03's main runs, its RGB-D runs, its ablation and notebook 09 all train through it;
- the specs come from the notebooks' resolved parameters: :func:`family_spec`,
  :func:`detector_spec`, :func:`main_runs`, :func:`ablation_runs` (the full model's runs are the
  main runs' jobs when the iterations agree).

Readers: :func:`trained_detector` (the weights a detector job trained, by the key it recorded),
:func:`detector_of` (the detector a spec names, trained if missing), :func:`records_of` (a family's
:class:`~thesislib.binpicking.relations.training.SceneRecord` lists and detections, from a detector
job's folder), :func:`model_of` (a relationship run's weights in its model), :func:`run_scores`
(its held-out scores, counts as arrays). Every job trains on a fixed number of threads (one here,
the CPUs of its allocation on SLURM), so its numbers do not depend on what runs beside it; they
do depend on that number and on the device, which its ``done.json`` records.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import ConcatDataset, Subset

from ..arguments import integer
from ..results import from_repo_root
from ..training import resume_for
from .detection.detector import (PRECISIONS, anchor_sizes_for, average_precision, choose_score_threshold, detect, feature_maps,
                                 native_bf16)
from .detection.detector_cache import DetectorSettings, cached_detector, load_cached
from .relations.experiment import (MODEL_KINDS, arm_name, fragment_free_scores, held_out_scores, load_scenes,
                                   make_model, train_with_curves)
from .relations.models import EDGE_BOXES, PAIR_SETS
from .relations.training import IMBALANCE, detection_records, make_records, train_relations
from .sources import real_splits, to_tensors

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


def family_spec(params: dict, family: str, data_dir) -> dict:
    """What names one family's data set in a job's spec: the source (``simulated``, ``vmrd``,
    ``coco`` and its root), the cache folder, the scene counts and splits, the image size, the seed."""
    from ..jobs import relative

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


def _data_of(spec: dict, workers: int = 1) -> dict[str, dict]:
    return {s["family"]: load_family(s, depth=spec["channels"] == 4, workers=workers) for s in spec["families"]}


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
    from ..reproducibility import choose_device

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
    from ..reproducibility import choose_device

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


def records_of(output: dict, family: str) -> dict[str, Any]:
    """A family's records from a :func:`detector_job`'s output: ``{"train", "val", "test"}`` lists of
    :class:`~thesislib.binpicking.relations.training.SceneRecord` (the held-out ones with the
    detector's boxes kept from its score threshold), ``"detections"`` (``{"val", "test"}``: the
    ``(boxes, scores)`` of each scene), ``"labels"`` and the slices ``"slices"``."""
    n_train, n_val, n = output["splits"][family]
    labels, threshold = _labels(output["labels"][family]), output["info"]["score_threshold"]
    maps = torch.from_numpy(np.asarray(output[f"maps_{family}"]))
    found = _found_of(output, f"{family}_")
    slices = {"train": slice(0, n_train), "val": slice(n_train, n_val), "test": slice(n_val, n)}
    detections = {"val": found[:n_val - n_train], "test": found[n_val - n_train:]}
    out = {"train": make_records(maps[slices["train"]], labels[slices["train"]])}
    for split in ("val", "test"):
        out[split] = make_records(maps[slices[split]], labels[slices[split]], detections[split], threshold)
    return out | {"detections": detections, "labels": labels, "slices": slices}


def detected_training_records(output: dict, folds: list[dict], family: str) -> list:
    """The training scenes of ``family`` as the detector sees them (cross-fitted): each scene's
    boxes are those of a detector that never trained on it -- a :func:`fold_detector_job` of
    ``folds`` for the detector's training scenes, the headline detector (``output``, a
    :func:`detector_job`'s) for the scenes held out from it -- kept from that detector's own score
    threshold, on the headline detector's maps (the ones the modules crop at test time), and
    labelled by :func:`~thesislib.binpicking.relations.training.detection_records`."""
    n_train = output["splits"][family][0]
    labels = _labels(output["labels"][family])[:n_train]
    maps = torch.from_numpy(np.asarray(output[f"maps_{family}"]))
    found, kept = [None] * n_train, [None] * n_train
    held = _found_of(output, f"held_{family}_")
    for k, f in zip(range(n_train - len(held), n_train), held):
        found[k], kept[k] = f, output["info"]["score_threshold"]
    for fold in folds:
        for k, f in zip(fold[f"scenes_{family}"].tolist(), _found_of(fold, f"{family}_")):
            found[k], kept[k] = f, fold["info"]["score_threshold"]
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


# what a relationship module learns from: the training scenes' ground-truth boxes (the thesis), the
# boxes a detector that never saw them finds there (cross-fitted, :func:`detected_training_records`),
# or both
TRAINING_BOXES = ("gt", "detections", "mix")


@dataclass(frozen=True)
class RelationSettings:
    """One relationship run besides its data: the model (``kind``, ``width``, ``margin`` and, for the
    GN, the ablation's ``edge_box``, ``embeddings``, ``message_passing`` and scored ``pairs``), its
    training (``iterations``, ``imbalance``, ``seed``, and the boxes it learns from, ``training``:
    :data:`TRAINING_BOXES`) and ``checkpoints`` along its learning curve (0: no curve)."""

    kind: str
    width: int
    margin: float
    iterations: int
    imbalance: str
    seed: int
    checkpoints: int = 0
    edge_box: str = "intersection"
    embeddings: bool = True
    message_passing: bool = True
    pairs: str = "intersection"
    training: str = "gt"

    def __post_init__(self):
        if self.kind not in MODEL_KINDS:
            raise ValueError(f"kind must be one of {', '.join(MODEL_KINDS)}; got {self.kind!r}")
        for name in ("width", "iterations"):
            integer(name, getattr(self, name), low=1)
        integer("checkpoints", self.checkpoints, low=0)
        integer("seed", self.seed)
        if self.imbalance not in IMBALANCE:
            raise ValueError(f"imbalance must be one of {', '.join(IMBALANCE)}; got {self.imbalance!r}")
        if self.edge_box not in EDGE_BOXES:
            raise ValueError(f"edge_box must be one of {', '.join(EDGE_BOXES)}; got {self.edge_box!r}")
        if self.pairs not in PAIR_SETS:
            raise ValueError(f"pairs must be one of {', '.join(PAIR_SETS)}; got {self.pairs!r}")
        if self.training not in TRAINING_BOXES:
            raise ValueError(f"training must be one of {', '.join(TRAINING_BOXES)}; got {self.training!r}")
        if self.kind == "baseline" and (self.edge_box, self.embeddings, self.message_passing, self.pairs) != \
                ("intersection", True, True, "intersection"):
            raise ValueError("edge_box, embeddings, message_passing and pairs are the GN's switches: leave them at "
                             "their defaults for the baseline")

    def make(self, in_channels: int = 256) -> torch.nn.Module:
        """The untrained model."""
        if self.kind == "baseline":
            return make_model("baseline", self.width, self.margin, in_channels)
        return make_model("gn", self.width, self.margin, in_channels, edge_box=self.edge_box,
                          embeddings=self.embeddings, message_passing=self.message_passing, pairs=self.pairs)


def relation_job(spec: dict) -> dict:
    """One relationship run (module doc): ``spec["records"]`` the folder of a :func:`detector_job`
    (relative to the repository root, or absolute), ``spec["family"]``, ``spec["settings"]`` (the
    fields of :class:`RelationSettings`), ``spec["fragment_pixels"]``, ``spec["device"]`` and, for a
    run that learns from detections, ``spec["folds"]``, the folders of the fold detectors' jobs
    (:func:`fold_detector_job`).

    Returns the weights ``model``; the values ``seconds``, ``pos_weight``, ``loss``, ``curves``
    and ``final`` (with a curve) and ``held_out`` (for ``"pred"`` and ``"gt"`` boxes, and
    ``"pred_no_fragments"`` where fragments are known: the threshold chosen on the validation
    scenes, its validation F1, the test F1 and, with ground-truth boxes, the test AP); and the
    per-scene test counts ``counts_<boxes>`` (tp, fp, fn)."""
    from ..jobs import read_output
    from ..reproducibility import choose_device

    settings, device = RelationSettings(**spec["settings"]), choose_device(spec["device"])
    output = read_output(from_repo_root(spec["records"]))
    records = records_of(output, spec["family"])
    if settings.training != "gt":
        detected = detected_training_records(output, [read_output(from_repo_root(f)) for f in spec["folds"]],
                                             spec["family"])
        records["train"] = detected + (records["train"] if settings.training == "mix" else [])
    size = spec["image_size"]
    torch.manual_seed(settings.seed)
    model = settings.make(records["train"][0].features.shape[0])
    resume = resume_for("relations")  # a requeued job continues its training
    if settings.checkpoints:
        out = train_with_curves(model, records["train"], records["val"], size, settings.iterations,
                                settings.checkpoints, settings.seed, settings.imbalance, progress=False, device=device,
                                resume=resume)
    else:
        trained = train_relations(model, records["train"], size, settings.iterations, seed=settings.seed,
                                  imbalance=settings.imbalance, progress=False, device=device, resume=resume)
        out = {k: trained[k] for k in ("seconds", "pos_weight", "loss")}
    held = {boxes: held_out_scores(model, records["val"], records["test"], size, boxes) for boxes in ("pred", "gt")}
    fragments = fragments_in_test(records, spec["fragment_pixels"], size)
    if fragments is not None:  # the same model and threshold, the fragments left out of the test scenes
        held["pred_no_fragments"] = fragment_free_scores(model, records["test"], size, held["pred"]["threshold"],
                                                         fragments)
    counts = {f"counts_{b}": np.asarray(h.pop("counts"), np.int64) for b, h in held.items()}
    return {"model": model.state_dict(), **out, "held_out": held, **counts}


def model_of(output: dict, settings: dict | RelationSettings, device, in_channels: int = 256) -> torch.nn.Module:
    """The trained model of a :func:`relation_job`'s output, on ``device``, in eval mode."""
    settings = settings if isinstance(settings, RelationSettings) else RelationSettings(**settings)
    model = settings.make(in_channels)
    model.load_state_dict(output["model"])
    return model.to(device).eval()


def run_scores(output: dict) -> dict:
    """A :func:`relation_job`'s held-out scores, each with its ``counts`` array back in place."""
    return {b: {**h, "counts": output[f"counts_{b}"]} for b, h in output["held_out"].items()}


def relation_spec(params: dict, records_folder, family: str, settings: RelationSettings, folds=()) -> dict:
    from ..jobs import relative

    if (settings.training != "gt") != bool(folds):
        raise ValueError("a run that learns from detections needs the fold detectors' folders (folds), and only it")
    return {"records": relative(records_folder), "family": family, "settings": asdict(settings),
            "image_size": int(params["image_size"]), "fragment_pixels": params["fragment_pixels"],
            "device": params["device"]} | ({"folds": [relative(f) for f in folds]} if folds else {})


def main_settings(params: dict, kind: str, k: int, curves: bool = True, training: str = "gt") -> RelationSettings:
    """Run ``k`` of model ``kind`` as notebook 03's main runs train it: seed ``seed + k``, with the
    learning curve's ``checkpoints`` (or none), on the boxes ``training`` names."""
    return RelationSettings(kind, params["width"], params["margin"], params["iterations"], params["imbalance"],
                            params["seed"] + k, checkpoints=params["checkpoints"] if curves else 0, training=training)


def main_runs(params: dict, records_folder, runs: int | None = None, curves: bool = True, training: str = "gt",
              folds=(), kinds=MODEL_KINDS) -> dict:
    """Notebook 03's main runs as jobs, ``{(family, kind, k): Job}``, the GN's first (they are longer):
    ``runs`` seeds (default ``params["runs"]``) of each model of ``kinds`` on each family, from the
    detector job whose folder is ``records_folder`` (the RGB-D runs: the RGB-D detector's, without
    ``curves``), learning from the boxes ``training`` names (with the fold detectors' job ``folds``
    where those are detections). Notebook 09 reads the same jobs."""
    from ..jobs import Job

    runs = params["runs"] if runs is None else runs
    kinds = sorted(kinds, key=lambda m: m != "gn")
    return {(f, kind, k): Job(relation_job, relation_spec(params, records_folder, f,
                                                          main_settings(params, kind, k, curves, training), folds))
            for f in params["families"].split(",") for kind in kinds for k in range(runs)}


def detection_runs(params: dict, records_folder, fold_folders) -> dict:
    """The runs that learn from the cross-fitted detections (no curves), ``{(family, arm, k): Job}``
    (:func:`~thesislib.binpicking.relations.experiment.arm_name`): ``detection_runs`` seeds of both models on the
    detections, ``mix_runs`` seeds of the GN on ground truth and detections together; run k has seed
    ``seed + k``, as main run k, with which it is paired."""
    out = {}
    for training, kinds, runs in (("detections", MODEL_KINDS, params["detection_runs"]),
                                  ("mix", ("gn",), params["mix_runs"])):
        jobs = main_runs(params, records_folder, runs, curves=False, training=training, folds=fold_folders, kinds=kinds)
        out |= {(f, arm_name(kind, training), k): job for (f, kind, k), job in jobs.items()}
    return out


def ablation_runs(params: dict, records_folder, variants, runs: dict) -> dict:
    """The ablation's runs as jobs, ``{(variant, pair_set, k): Job}`` on ``params["ablation_family"]``
    (``variants``: ``((edge_box, embeddings, message_passing), pair_set)``; ``runs``: seeds per
    ``pair_set``). The full model's run ``k`` is main run ``k`` (the same job, so it trains once)
    when the iterations agree and there is such a run."""
    from ..jobs import Job

    family, jobs = params["ablation_family"], {}
    main = main_runs(params, records_folder)
    for variant, pair_set in variants:
        edge_box, embeddings, message_passing = variant
        for k in range(runs[pair_set]):
            if (variant, pair_set) == (("intersection", True, True), None) and \
                    params["ablation_iterations"] == params["iterations"] and k < params["runs"]:
                jobs[(variant, pair_set, k)] = main[(family, "gn", k)]
                continue
            settings = RelationSettings("gn", params["width"], params["margin"], params["ablation_iterations"],
                                        params["imbalance"], params["seed"] + k, edge_box=edge_box,
                                        embeddings=embeddings, message_passing=message_passing,
                                        pairs=pair_set or "intersection")
            jobs[(variant, pair_set, k)] = Job(relation_job, relation_spec(params, records_folder, family, settings))
    return dict(sorted(jobs.items(), key=lambda kv: (kv[0][1] != "all", not kv[0][0][2])))  # the longest first


def job_work(spec: dict) -> float:
    """A job's work for ``make plan-full``: a relationship run's training batches; a detector's
    batches times 4 (one detector batch costs about three GN batches, ``benchmarks/bench_training_steps.py``)."""
    if "settings" in spec:
        return float(spec["settings"]["iterations"])
    return float(spec.get("fold_iterations", spec["detector_iterations"]) * 4)
