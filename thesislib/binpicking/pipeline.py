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

from ..checks import integer
from ..results import resolve_results_dir
from ..training import resume_for
from .detection.detector import (PRECISIONS, anchor_sizes_for, average_precision, choose_score_threshold, detect, feature_maps,
                                 native_bf16)
from .detection.detector_cache import DetectorSettings, cached_detector, load_cached
from .relations.experiment import (MODEL_KINDS, fragment_free_scores, held_out_scores, load_scenes, make_model,
                                   train_with_curves)
from .relations.models import EDGE_BOXES, PAIR_SETS
from .relations.training import IMBALANCE, make_records, train_relations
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


def detector_precision(choice: str, device) -> str:
    """``"bf16"`` or ``"fp32"`` as notebook 03's ``detector_precision`` asks; ``"auto"``: bfloat16
    where ``device`` computes it natively (:func:`~thesislib.binpicking.detection.detector.native_bf16`), else float32."""
    if choice == "auto":
        return "bf16" if native_bf16(device) else "fp32"
    if choice not in PRECISIONS:
        raise ValueError(f"detector_precision must be auto or one of {', '.join(PRECISIONS)}; got {choice!r}")
    return choice


def _detector_settings(params: dict, channels: int, anchor_sizes, precision: str) -> DetectorSettings:
    return DetectorSettings(image_size=params["image_size"], iterations=params["detector_iterations"],
                            in_channels=channels, width=params["detector_width"], lr=params["detector_lr"],
                            anchor_sizes=tuple(anchor_sizes), seed=params["seed"], precision=precision,
                            threads=params.get("detector_threads", 1))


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
    settings = _detector_settings(params, channels, anchor_sizes_for(objects),
                                  detector_precision(params["detector_precision"], device))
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
        images, labels = load_scenes(resolve_results_dir(spec["data_dir"]), spec["family"], spec["n_scenes"], spec["image_size"],
                                     spec["seed"], workers, depth=depth)
        n_val, skipped = spec["n_val"], []
    else:
        train, val, test, skipped = real_splits(spec["source"], Path(spec["root"]), n_train, spec["n_val"],
                                                spec["n_test"])
        images, labels = to_tensors(train + val + test, spec["image_size"])
        n_train, n_val = len(train), len(val)
    return split_family(images, labels, n_train, n_val) | {"skipped": skipped}


DETECTOR_PARAMS = ("image_size", "detector_iterations", "detector_width", "detector_lr", "detector_precision",
                   "detector_threads", "detector_holdout", "fragment_pixels", "score_threshold", "seed", "device")


def detector_spec(params: dict, channels: int, data_dir) -> dict:
    """The spec of :func:`detector_job` from notebook 03's resolved ``params``."""
    if channels not in (3, 4):
        raise ValueError(f"channels must be 3 (RGB) or 4 (RGB-D), got {channels!r}")
    return {"families": [family_spec(params, f, data_dir) for f in params["families"].split(",")],
            "channels": channels, **{k: params[k] for k in DETECTOR_PARAMS}}


def _data_of(spec: dict, workers: int = 1) -> dict[str, dict]:
    return {s["family"]: load_family(s, depth=spec["channels"] == 4, workers=workers) for s in spec["families"]}


def detector_of(spec: dict, device, data: dict | None = None, curve: bool = False) -> tuple[torch.nn.Module, dict]:
    """The detector a :func:`detector_spec` names, on ``device``, and its summary
    (:func:`chapter_detector`): read from its cache, trained there first if missing."""
    data = data if data is not None else _data_of(spec)
    fragments = fragment_masks(data, spec["fragment_pixels"], spec["image_size"])
    return chapter_detector(resolve_results_dir(spec["families"][0]["data_dir"]), data, spec, spec["channels"], fragments, device,
                            curve=curve)


def trained_detector(spec: dict, info: dict, device) -> torch.nn.Module:
    """The detector that the detector job of ``spec`` trained, read from its cache folder by the key
    the job recorded in ``info`` (its output's ``info``): the very weights whose maps and boxes the
    relationship modules learned from, whatever device reads them (a detector trained on a GPU is
    not trained again on a CPU). ``FileNotFoundError`` when the cache folder is gone."""
    folder = resolve_results_dir(spec["families"][0]["data_dir"]) / "detectors" / info["key"]
    model, why = load_cached(folder, _detector_settings(spec, spec["channels"], info["anchor_sizes"], info["precision"]))
    if model is None:
        raise FileNotFoundError(f"{folder}: {why}; delete the detector job's folder and run notebook 03 again")
    return model.to(device).eval()


def _label_values(label: dict) -> dict:
    keep = ("boxes", "edges", "tags", "physical_edges", "visible_pixels", "image_id")
    return {k: label.get(k) for k in keep}


def detector_job(spec: dict) -> dict:
    """One detector (module doc) and its records of every family: ``maps_<family>`` (float16,
    every scene), ``boxes_<family>``, ``scores_<family>``, ``counts_<family>`` (the detections
    of the validation then the test scenes, concatenated, with the number per scene), and the
    values ``info`` (:func:`chapter_detector`'s summary) and ``labels`` (per family, the labels
    the relationship modules and their scores read)."""
    from ..reproducibility import choose_device

    device = choose_device(spec["device"])
    data = _data_of(spec)
    detector, info = detector_of(spec, device, data, curve=True)
    channels, out = spec["channels"], {"info": info, "labels": {}, "splits": {}}
    folder = resolve_results_dir(spec["families"][0]["data_dir"])
    for family, d in data.items():
        maps = feature_maps(detector, d["images"][:, :channels], dtype=torch.float16, spill_bytes=2e9, folder=folder)
        found = detect(detector, d["images"][d["val"].start:, :channels])
        out[f"maps_{family}"] = maps.cpu().numpy()
        out[f"boxes_{family}"] = np.concatenate([b for b, _ in found] or [np.zeros((0, 4), np.float32)])
        out[f"scores_{family}"] = np.concatenate([s for _, s in found] or [np.zeros(0, np.float32)])
        out[f"counts_{family}"] = np.array([len(b) for b, _ in found], np.int64)
        out["labels"][family] = [_label_values(l) for l in d["labels"]]
        out["splits"][family] = [d["train"].stop, d["val"].stop, len(d["labels"])]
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
    ends = np.cumsum(output[f"counts_{family}"])
    found = [(b, s) for b, s in zip(np.split(output[f"boxes_{family}"], ends[:-1]),
                                    np.split(output[f"scores_{family}"], ends[:-1]))]
    slices = {"train": slice(0, n_train), "val": slice(n_train, n_val), "test": slice(n_val, n)}
    detections = {"val": found[:n_val - n_train], "test": found[n_val - n_train:]}
    out = {"train": make_records(maps[slices["train"]], labels[slices["train"]])}
    for split in ("val", "test"):
        out[split] = make_records(maps[slices[split]], labels[slices[split]], detections[split], threshold)
    return out | {"detections": detections, "labels": labels, "slices": slices}


def fragments_in_test(records: dict, fragment_pixels: float, image_size: int) -> list | None:
    """Per test scene, which objects are fragments (fewer visible pixels than ``fragment_pixels``
    at 256 x 256); ``None`` when the source does not know its objects' visible pixels."""
    masks = fragment_masks({"test": {"labels": records["labels"][records["slices"]["test"]]}}, fragment_pixels,
                           image_size)
    return None if masks is None else masks["test"]


@dataclass(frozen=True)
class RelationSettings:
    """One relationship run besides its data: the model (``kind``, ``width``, ``margin`` and, for the
    GN, the ablation's ``edge_box``, ``embeddings``, ``message_passing`` and scored ``pairs``), its
    training (``iterations``, ``imbalance``, ``seed``) and ``checkpoints`` along its learning curve
    (0: no curve)."""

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
    fields of :class:`RelationSettings`), ``spec["fragment_pixels"]`` and ``spec["device"]``.

    Returns the weights ``model``; the values ``seconds``, ``pos_weight``, ``loss``, ``curves``
    and ``final`` (with a curve) and ``held_out`` (for ``"pred"`` and ``"gt"`` boxes, and
    ``"pred_no_fragments"`` where fragments are known: the threshold chosen on the validation
    scenes, its validation F1, the test F1 and, with ground-truth boxes, the test AP); and the
    per-scene test counts ``counts_<boxes>`` (tp, fp, fn)."""
    from ..jobs import read_output
    from ..reproducibility import choose_device

    settings, device = RelationSettings(**spec["settings"]), choose_device(spec["device"])
    records = records_of(read_output(resolve_results_dir(spec["records"])), spec["family"])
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


def relation_spec(params: dict, records_folder, family: str, settings: RelationSettings) -> dict:
    from ..jobs import relative

    return {"records": relative(records_folder), "family": family, "settings": asdict(settings),
            "image_size": int(params["image_size"]), "fragment_pixels": params["fragment_pixels"],
            "device": params["device"]}


def main_settings(params: dict, kind: str, k: int, curves: bool = True) -> RelationSettings:
    """Run ``k`` of model ``kind`` as notebook 03's main runs train it: seed ``seed + k``, with the
    learning curve's ``checkpoints`` (or none)."""
    return RelationSettings(kind, params["width"], params["margin"], params["iterations"], params["imbalance"],
                            params["seed"] + k, checkpoints=params["checkpoints"] if curves else 0)


def main_runs(params: dict, records_folder, runs: int | None = None, curves: bool = True) -> dict:
    """Notebook 03's main runs as jobs, ``{(family, kind, k): Job}``, the GN's first (they are longer):
    ``runs`` seeds (default ``params["runs"]``) of each model on each family, from the detector job
    whose folder is ``records_folder`` (the RGB-D runs: the RGB-D detector's, without ``curves``).
    Notebook 09 reads the same jobs."""
    from ..jobs import Job

    runs = params["runs"] if runs is None else runs
    kinds = sorted(MODEL_KINDS, key=lambda m: m != "gn")
    return {(f, kind, k): Job(relation_job, relation_spec(params, records_folder, f,
                                                          main_settings(params, kind, k, curves)))
            for f in params["families"].split(",") for kind in kinds for k in range(runs)}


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
    return float(spec["detector_iterations"] * 4)
