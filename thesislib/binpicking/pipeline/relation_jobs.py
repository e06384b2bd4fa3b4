"""The relationship runs of notebook 03 as jobs (:mod:`thesislib.jobs`): one seed of one model
variant (:class:`RelationSettings`) on one family of a detector job's records, and the plans of
the arms' runs (:func:`arm_runs`, from :data:`~thesislib.binpicking.relations.arms.ARMS`) and the
ablation's (:func:`ablation_runs`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np
import torch

from ...arguments import integer
from ...results import from_repo_root
from ...training import resume_for
from ..relations.arms import MODEL_KINDS, TRAINING_BOXES, Arm, arm_name, detection_arms, make_model
from ..relations.models import EDGE_BOXES, PAIR_SETS
from ..relations.protocol import fragment_free_scores, held_out_scores, train_with_curves, validation_sweep
from ..relations.training import IMBALANCE, train_relations
from .detector_jobs import detected_training_records, fragments_in_test, records_of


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
    fields of :class:`RelationSettings`), ``spec["fragment_pixels"]``, ``spec["device"]``, optionally
    ``spec["score_threshold"]`` (the detector score from which the validation and test scenes' boxes
    are kept; absent: the detector job's own, :func:`records_of`) and, for a run that learns from
    detections, ``spec["folds"]``, the folders of the fold detectors' jobs
    (:func:`fold_detector_job`), whose boxes on the training scenes are kept from the same
    ``score_threshold`` when it is given (so that the training boxes look like the test boxes;
    without it, from each detector's own).

    Returns the weights ``model``; the values ``seconds``, ``pos_weight``, ``loss``, ``curves``
    and ``final`` (with a curve), ``score_threshold`` (the one the held-out boxes were kept from)
    and ``held_out`` (for ``"pred"`` and ``"gt"`` boxes, and ``"pred_no_fragments"`` where fragments
    are known: the threshold chosen on the validation scenes, its validation F1, the test F1 and,
    with ground-truth boxes, the test AP); and the per-scene test counts ``counts_<boxes>`` (tp, fp,
    fn)."""
    from ...jobs import read_output
    from ...reproducibility import choose_device

    settings, device = RelationSettings(**spec["settings"]), choose_device(spec["device"])
    output = read_output(from_repo_root(spec["records"]))
    given = spec.get("score_threshold")
    records = records_of(output, spec["family"], given)
    if settings.training != "gt":
        detected = detected_training_records(output, [read_output(from_repo_root(f)) for f in spec["folds"]],
                                             spec["family"], given)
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
    held = _held_out(model, records, size, spec["fragment_pixels"])
    return {"model": model.state_dict(), **out, "score_threshold": records["score_threshold"], **held}


def _held_out(model, records: dict, image_size: int, fragment_pixels, boxes=("pred", "gt")) -> dict:
    """A trained model's ``held_out`` scores with each kind of ``boxes`` (and ``"pred_no_fragments"``
    with the detector's where fragments are known) and their per-scene test counts ``counts_<boxes>``,
    as :func:`relation_job` returns them."""
    held = {b: held_out_scores(model, records["val"], records["test"], image_size, b) for b in boxes}
    fragments = fragments_in_test(records, fragment_pixels, image_size)
    if "pred" in held and fragments is not None:  # the same model and threshold, without the fragments
        held["pred_no_fragments"] = fragment_free_scores(model, records["test"], image_size, held["pred"]["threshold"],
                                                         fragments)
    counts = {f"counts_{b}": np.asarray(h.pop("counts"), np.int64) for b, h in held.items()}
    return {"held_out": held, **counts}


def _trained_run(spec: dict):
    """The trained model of the :func:`relation_job` whose spec is ``spec["run"]`` and whose folder
    is ``spec["model"]``, on the run's device, with the detector job's output it read."""
    from ...jobs import read_output
    from ...reproducibility import choose_device

    run, device = spec["run"], choose_device(spec["run"]["device"])
    output = read_output(from_repo_root(run["records"]))
    trained = read_output(from_repo_root(spec["model"]))
    channels = int(np.asarray(output[f"maps_{run['family']}"]).shape[1])
    return model_of(trained, run["settings"], device, channels), trained, output


def rescore_job(spec: dict) -> dict:
    """A finished :func:`relation_job` (``spec["run"]``: its spec; ``spec["model"]``: its folder)
    scored again with the detector's boxes kept from another score threshold,
    ``spec["score_threshold"]``: its trained model, read back, predicts on the validation and test
    scenes at that threshold, its edge threshold is chosen on validation again, and the test scenes
    are scored, as the run itself would have scored them had its spec held that threshold (the
    training of a run on ground-truth boxes does not depend on it). Returns what
    :func:`relation_job` returns besides its weights and training: ``score_threshold``,
    ``held_out`` and ``counts_<boxes>``; the ground-truth boxes' scores are the run's own (they do
    not depend on the detector's threshold)."""
    if spec["run"]["settings"].get("training", "gt") != "gt":
        raise ValueError("only a run trained on ground-truth boxes can be scored at another threshold: a run on "
                         "detections trains on boxes kept from its own (plan it with score_threshold)")
    model, trained, output = _trained_run(spec)
    records = records_of(output, spec["run"]["family"], spec["score_threshold"])
    held = _held_out(model, records, spec["run"]["image_size"], spec["run"]["fragment_pixels"], boxes=("pred",))
    held["held_out"]["gt"] = trained["held_out"]["gt"]
    return {"score_threshold": records["score_threshold"], **held, "counts_gt": np.asarray(trained["counts_gt"])}


def threshold_sweep_job(spec: dict) -> dict:
    """A finished :func:`relation_job` (``spec["run"]``, ``spec["model"]``, as :func:`rescore_job`
    reads them) on the validation scenes with the detector's boxes kept from each score threshold of
    ``spec["grid"]``: the values ``val_f1`` and ``edge_threshold``, one per threshold
    (:func:`~thesislib.binpicking.relations.protocol.validation_sweep`)."""
    model, _, output = _trained_run(spec)
    records = records_of(output, spec["run"]["family"])
    return validation_sweep(model, records["val"], records["detections"]["val"], spec["run"]["image_size"],
                            spec["grid"])


def model_of(output: dict, settings: dict | RelationSettings, device, in_channels: int = 256) -> torch.nn.Module:
    """The trained model of a :func:`relation_job`'s output, on ``device``, in eval mode."""
    settings = settings if isinstance(settings, RelationSettings) else RelationSettings(**settings)
    model = settings.make(in_channels)
    model.load_state_dict(output["model"])
    return model.to(device).eval()


def run_scores(output: dict) -> dict:
    """A :func:`relation_job`'s held-out scores, each with its ``counts`` array back in place."""
    return {b: {**h, "counts": output[f"counts_{b}"]} for b, h in output["held_out"].items()}


def relation_spec(params: dict, records_folder, family: str, settings: RelationSettings, folds=(),
                  score_threshold: float | None = None) -> dict:
    """The spec of :func:`relation_job`: ``score_threshold``, when given, is the detector score from
    which the run's validation and test boxes (and, learning from detections, its training boxes)
    are kept; ``None`` leaves it out of the spec (the detector job's own threshold, and the key the
    run always had)."""
    from ...jobs import relative

    if (settings.training != "gt") != bool(folds):
        raise ValueError("a run that learns from detections needs the fold detectors' folders (folds), and only it")
    return {"records": relative(records_folder), "family": family, "settings": asdict(settings),
            "image_size": int(params["image_size"]), "fragment_pixels": params["fragment_pixels"],
            "device": params["device"]} | ({"folds": [relative(f) for f in folds]} if folds else {}) | \
        ({"score_threshold": float(score_threshold)} if score_threshold is not None else {})


def _threshold_of(score_threshold, family: str) -> float | None:
    """``score_threshold`` for ``family``: one number for every family, ``{family: threshold}``, or
    ``None``."""
    if isinstance(score_threshold, Mapping):
        return score_threshold.get(family)
    return score_threshold


def main_settings(params: dict, kind: str, k: int, curves: bool = True, training: str = "gt") -> RelationSettings:
    """Run ``k`` of model ``kind`` as notebook 03's main runs train it: seed ``seed + k``, with the
    learning curve's ``checkpoints`` (or none), on the boxes ``training`` names."""
    return RelationSettings(kind, params["width"], params["margin"], params["iterations"], params["imbalance"],
                            params["seed"] + k, checkpoints=params["checkpoints"] if curves else 0, training=training)


def main_runs(params: dict, records_folder, runs: int | None = None, curves: bool = True, training: str = "gt",
              folds=(), kinds=MODEL_KINDS, score_threshold=None) -> dict:
    """Notebook 03's main runs as jobs, ``{(family, kind, k): Job}``, the GN's first (they are longer):
    ``runs`` seeds (default ``params["runs"]``) of each model of ``kinds`` on each family, from the
    detector job whose folder is ``records_folder`` (the RGB-D runs: the RGB-D detector's, without
    ``curves``), learning from the boxes ``training`` names (with the fold detectors' job ``folds``
    where those are detections), with the detector's boxes kept from ``score_threshold`` (one
    number, ``{family: threshold}`` or ``None``: :func:`relation_spec`). Notebook 09 reads the same
    jobs."""
    from ...jobs import Job

    runs = params["runs"] if runs is None else runs
    kinds = sorted(kinds, key=lambda m: m != "gn")
    return {(f, kind, k): Job(relation_job, relation_spec(params, records_folder, f,
                                                          main_settings(params, kind, k, curves, training), folds,
                                                          _threshold_of(score_threshold, f)))
            for f in params["families"].split(",") for kind in kinds for k in range(runs)}


def detection_runs(params: dict, records_folder, fold_folders) -> dict:
    """The runs of the arms that learn from the cross-fitted detections (no curves),
    ``{(family, arm, k): Job}``: :func:`arm_runs` of
    :func:`~thesislib.binpicking.relations.arms.detection_arms`, flat (``make plan-full``);
    run k has seed ``seed + k``, as main run k, with which it is paired."""
    return {(family, name, k): job for family, arms in arm_runs(params, records_folder, detection_arms(),
                                                                fold_folders).items()
            for name, planned in arms.items() for k, job in enumerate(planned)}


def arm_runs(params: dict, records_folder, arms: Sequence[Arm], fold_folders=(), runs: int | None = None,
             curves: bool = True, score_threshold=None) -> dict[str, dict[str, list]]:
    """The runs of ``arms`` (rows of :data:`~thesislib.binpicking.relations.arms.ARMS`) as jobs,
    ``{family: {arm name: [Job of seed 0, 1, ...]}}``, the GN's arms first (they are longer): each
    arm's seeds (``runs``, when given, for every arm: the RGB-D rows, notebook 09's model runs), with
    learning curves where the arm records them and ``curves`` allows, from the detector job whose
    folder is ``records_folder``; an arm that learns from detections reads the fold detectors' jobs
    ``fold_folders``. Jobs run in the order they appear here: family by family, and within a family
    the GN's arms first (for notebook 03's main runs the order it always had). ``score_threshold``
    (one number, ``{family: threshold}``, or ``None`` for the detector job's own): the detector score
    from which every run's validation and test boxes, and the training boxes of an arm that learns
    from detections, are kept (:func:`relation_spec`)."""
    names = [a.name for a in arms]
    if len(set(names)) != len(names):
        raise ValueError(f"arms must name each arm once; got {', '.join(names)}")
    if any(a.learns_from_detections for a in arms) and not fold_folders:
        raise ValueError("fold_folders: an arm that learns from detections needs the fold detectors' job folders")
    planned: dict[str, dict[str, list]] = {}
    for arm in sorted(arms, key=lambda a: a.model != "gn"):
        flat = main_runs(params, records_folder, arm.seeds(params) if runs is None else runs,
                         curves=curves and arm.curves, training=arm.training,
                         folds=fold_folders if arm.learns_from_detections else (), kinds=(arm.model,),
                         score_threshold=score_threshold)
        for family in params["families"].split(","):
            planned.setdefault(family, {})[arm.name] = [job for (f, _, _), job in flat.items() if f == family]
    return planned


@dataclass
class ArmRuns:
    """The finished runs of some arms, ``[family][arm name]`` → one entry per seed: each run's job,
    its output (:func:`relation_job`) and its held-out scores (:func:`run_scores`), and whether it
    was read from its job's folder rather than run now."""

    jobs: dict
    outputs: dict
    scores: dict
    cached: dict

    @classmethod
    def run(cls, planned: Mapping[str, Mapping[str, list]], nb) -> "ArmRuns":
        """Run the jobs of :func:`arm_runs` that are not done, on the notebook ``nb``'s executor
        (:class:`thesislib.notebook.Notebook`), and read every output back."""
        from ...jobs import complete

        cached = {f: {a: [complete(job.folder(nb.jobs)) for job in js] for a, js in arms.items()}
                  for f, arms in planned.items()}
        outputs = nb.run_jobs(planned)
        scores = {f: {a: [run_scores(o) for o in outs] for a, outs in arms.items()} for f, arms in outputs.items()}
        return cls(jobs=dict(planned), outputs=outputs, scores=scores, cached=cached)

    @classmethod
    def none(cls) -> "ArmRuns":
        """No runs (a notebook that trains no arm of this kind)."""
        return cls({}, {}, {}, {})

    def has(self, family: str, arm: str) -> bool:
        """Whether ``arm`` ran on ``family``, with at least one seed."""
        return bool(self.outputs.get(family, {}).get(arm))

    def model(self, family: str, arm: str, device, k: int = 0) -> torch.nn.Module:
        """Run ``k``'s trained model, on ``device``, in eval mode."""
        return model_of(self.outputs[family][arm][k], self.jobs[family][arm][k].spec["settings"], device)

    def threshold(self, family: str, arm: str, boxes: str, k: int = 0) -> float:
        """Run ``k``'s edge threshold with ``boxes`` (``"pred"`` or ``"gt"``), chosen on validation."""
        return self.scores[family][arm][k][boxes]["threshold"]

    def by_model(self, family: str, values: str = "scores") -> dict[str, list]:
        """The ground-truth-trained arms' ``values`` (``scores``, ``outputs`` or ``cached``) of
        ``family`` by model kind, ``{"baseline": [...], "gn": [...]}``, in :data:`MODEL_KINDS` order."""
        table = getattr(self, values)[family]
        return {kind: table[arm_name(kind, "gt")] for kind in MODEL_KINDS if arm_name(kind, "gt") in table}

    def count(self) -> tuple[int, int]:
        """How many runs, and how many of them were read from their job folders."""
        flags = [c for arms in self.cached.values() for runs in arms.values() for c in runs]
        return len(flags), sum(flags)

    def score_threshold(self, family: str, arm: str, k: int = 0) -> float | None:
        """The detector score from which run ``k``'s held-out boxes were kept (``None``: not recorded)."""
        value = self.outputs[family][arm][k].get("score_threshold")
        return None if value is None else float(value)

    def _arms(self, arms) -> dict:
        return {f: [a for a in table if arms is None or a in arms] for f, table in self.outputs.items()}

    def rescoring(self, thresholds: Mapping[str, float], root, arms: Sequence[str] | None = None) -> dict:
        """The :func:`rescore_job`\\ s that score the runs of ``arms`` (default: every arm held; each
        must be trained on ground-truth boxes) with the detector's boxes kept from ``thresholds``
        (``{family: score threshold}``), ``{family: {arm: {k: Job}}}``: one per run whose held-out
        boxes were kept from another threshold (a run already there needs none). ``root``: the
        folder of the runs' jobs (``nb.jobs``)."""
        from ...jobs import Job, relative

        planned = {}
        for family, names in self._arms(arms).items():
            if family not in thresholds:
                continue
            t = float(thresholds[family])
            for arm in names:
                for k, job in enumerate(self.jobs[family][arm]):
                    own = self.score_threshold(family, arm, k)
                    if own is not None and abs(own - t) < 1e-9:
                        continue
                    planned.setdefault(family, {}).setdefault(arm, {})[k] = Job(rescore_job, {
                        "run": dict(job.spec), "model": relative(job.folder(root)), "score_threshold": t})
        return planned

    def rescored(self, outputs: Mapping, arms: Sequence[str] | None = None) -> "ArmRuns":
        """The runs of ``arms`` (default: every arm held) with the held-out scores of ``outputs`` (the
        :func:`rescore_job` outputs of :meth:`rescoring`, ``{family: {arm: {k: output}}}``) in place
        of theirs where a run has one: what :attr:`scores` and the report read is then at the
        rescoring's threshold. The weights, curves and training seconds stay the runs' own (a
        learning curve's validation F1 with the detector's boxes stays at the threshold the run was
        trained with)."""
        kept = self._arms(arms)
        new = {f: {a: [{**o, **outputs.get(f, {}).get(a, {}).get(k, {})} for k, o in enumerate(self.outputs[f][a])]
                   for a in names} for f, names in kept.items()}
        return ArmRuns(jobs={f: {a: self.jobs[f][a] for a in names} for f, names in kept.items()}, outputs=new,
                       scores={f: {a: [run_scores(o) for o in outs] for a, outs in arms_.items()}
                               for f, arms_ in new.items()},
                       cached={f: {a: self.cached[f][a] for a in names} for f, names in kept.items()})

    def at_threshold(self, thresholds: Mapping[str, float], nb, arms: Sequence[str] | None = None) -> "ArmRuns":
        """:meth:`rescored` after running the jobs of :meth:`rescoring` on the notebook ``nb``'s
        executor (each read back from its folder when it is done: cached and resumable like the runs)."""
        return self.rescored(nb.run_jobs(self.rescoring(thresholds, nb.jobs, arms)), arms)

    def sweeps(self, grids: Mapping[str, Sequence[float]], root, arm: str = "gn/gt") -> dict:
        """The :func:`threshold_sweep_job` of every run of ``arm`` on each family of ``grids``
        (``{family: detector score thresholds}``), ``{family: [Job per seed]}``."""
        from ...jobs import Job, relative

        return {f: [Job(threshold_sweep_job, {"run": dict(job.spec), "model": relative(job.folder(root)),
                                              "grid": [float(t) for t in grid]}) for job in self.jobs[f][arm]]
                for f, grid in grids.items() if self.has(f, arm)}


def ablation_runs(params: dict, records_folder, variants, runs: dict) -> dict:
    """The ablation's runs as jobs, ``{(variant, pair_set, k): Job}`` on ``params["ablation_family"]``
    (``variants``: ``((edge_box, embeddings, message_passing), pair_set)``; ``runs``: seeds per
    ``pair_set``). The full model's run ``k`` is main run ``k`` (the same job, so it trains once)
    when the iterations agree and there is such a run."""
    from ...jobs import Job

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
