"""The detector score threshold from which notebook 03's relationship modules receive the detector's
boxes, chosen for the graph: per family, on the validation scenes, by the end-to-end relationship F1
of the ground-truth-trained runs of both models (the quantity the chapter reports; both, so that the
threshold favours neither side of the GN − baseline comparison), rather than by the box F1 on
held-out training scenes (the detector's own rule, :func:`~thesislib.binpicking.detection.detector.choose_score_threshold`).

- :func:`graph_thresholds` -- the glue: each run on ground-truth boxes swept over the grid
  (:func:`~thesislib.binpicking.pipeline.threshold_sweep_job`), the choice
  (:func:`~thesislib.binpicking.relations.protocol.choose_graph_threshold`, pure), every
  ground-truth-trained run scored again at the chosen threshold
  (:func:`~thesislib.binpicking.pipeline.rescore_job`), the GN runs also at the other rule's, and
  the records rebuilt at the chosen threshold;
- :func:`threshold_entry` -- what ``metrics["graph_threshold"][family][rule]`` records at one
  threshold; :func:`graph_threshold_table` and :func:`graph_threshold_lines` show them.

The ground-truth-trained runs' training does not depend on the threshold, so choosing it from them
and then scoring them there is no second look at the test scenes: nothing is chosen on test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..detection.detector import choose_score_threshold
from ..pipeline import records_at
from ..relations.protocol import choose_graph_threshold, graph_grid
from ..relations.training import kept_detections
from .scores import obstructed_recall

GRAPH_RULES = ("end_to_end", "box_f1")  # the values of notebook 03's graph_threshold
RULE_NAMES = {"end_to_end": "end-to-end F1 (validation)", "box_f1": "box F1 (held-out training scenes)",
              "given": "given (score_threshold)"}
GRAPH_ARM = "gn/gt"  # the runs whose numbers the record shows at each rule's threshold
# the runs the threshold is chosen from: trained on ground truth, whatever the threshold, both models
# with equal weight, so that the choice favours neither side of GN − baseline
CHOSEN_FROM = ("gn/gt", "baseline/gt")


def _box_f1(labels: Sequence[dict], detections, threshold: float) -> float | None:
    """The detector's box F1 at ``threshold`` (matched as its AP is), ``None`` without any object."""
    truth = [l["boxes"] for l in labels]
    if not sum(map(len, truth)):
        return None
    return float(choose_score_threshold(truth, detections, grid=(threshold,))["f1"])


def threshold_entry(scores: Sequence[dict], records: Mapping, threshold: float) -> dict:
    """One threshold of ``metrics["graph_threshold"][family]``: the GN runs' (``scores``: each run's
    :func:`~thesislib.binpicking.pipeline.run_scores` at ``threshold``) mean validation F1 with the
    detector's boxes (``val_end_to_end_f1``, each run at its own edge threshold chosen there) and on
    the test scenes (``end_to_end_f1``, with ``end_to_end_f1_runs``), and the detector's numbers at
    ``threshold`` on the family's ``records`` (:func:`~thesislib.binpicking.pipeline.records_of`):
    box F1 on the validation and test scenes, the test scenes' ``obstructed_recall`` and kept boxes
    per image."""
    labels = {split: records["labels"][records["slices"][split]] for split in ("val", "test")}
    found = records["detections"]
    kept = kept_detections(found["test"], threshold)
    test = [float(s["pred"]["test_f1"]) for s in scores]
    return {"threshold": float(threshold),
            "val_end_to_end_f1": float(np.mean([s["pred"]["val_f1"] for s in scores])),
            "end_to_end_f1": float(np.mean(test)), "end_to_end_f1_runs": test,
            "val_box_f1": _box_f1(labels["val"], found["val"], threshold),
            "box_f1": _box_f1(labels["test"], found["test"], threshold),
            "obstructed_recall": obstructed_recall(labels["test"], kept)["obstructed_recall"],
            "kept_per_image": float(np.mean([len(b) for b in kept])) if kept else 0.0}


@dataclass
class ChosenThreshold:
    """What :func:`graph_thresholds` gives notebook 03: ``info``, ``metrics["graph_threshold"]``;
    ``thresholds``, the chosen score threshold per family; ``main``, the ground-truth-trained runs
    (:class:`~thesislib.binpicking.pipeline.ArmRuns`) with their held-out scores at it; and
    ``records``, each family's records with the detector's boxes kept from it."""

    info: dict
    thresholds: dict
    main: object
    records: dict


def graph_thresholds(main, detected, params: Mapping, nb, arm: str = GRAPH_ARM,
                     chosen_from: Sequence[str] = CHOSEN_FROM) -> ChosenThreshold:
    """The graph's score threshold of every family of ``main`` (the ground-truth-trained runs,
    :class:`~thesislib.binpicking.pipeline.ArmRuns`, scored at the detector's own threshold) from the
    RGB detector of ``detected`` (:class:`~.scores.Detected`), on the notebook ``nb``'s executor:

    1. each run of the arms ``chosen_from`` (both models on ground-truth boxes) on the validation
       scenes at every threshold of :func:`~thesislib.binpicking.relations.protocol.graph_grid`
       (0.1, ..., 0.9 and the box-F1 rule's threshold), with its own edge threshold chosen there,
       one job per run;
    2. the end-to-end threshold: the best mean of the arms' means over their runs (each arm
       weighted equally), ties to the one nearest the box-F1 rule's
       (:func:`~thesislib.binpicking.relations.protocol.choose_graph_threshold`);
    3. the chosen one: ``params["score_threshold"]`` when given, else the rule
       ``params.get("graph_threshold", "end_to_end")`` names (``"end_to_end"`` or ``"box_f1"``,
       the detector's held-out box F1, 0.5 when no held-out scene holds an object);
    4. every run of ``main`` scored again at the chosen threshold and the runs of ``arm`` also at
       the other rule's (one job per run not already there, :meth:`ArmRuns.at_threshold`), so that
       the record holds both thresholds' numbers and the records are rebuilt at the chosen one.

    ``info[family]``: ``rule`` (the parameter), ``chosen`` (``"end_to_end"``, ``"box_f1"`` or
    ``"given"``), ``threshold`` (the chosen one), ``box_f1`` and ``end_to_end`` (and ``given``, else
    ``None``): :func:`threshold_entry` at each rule's threshold; ``grid``,
    ``val_f1_by_threshold`` (the arms' mean validation F1 at each threshold of the grid, what the
    choice read) and ``val_f1_by_threshold_runs`` (per arm, each run's), ``runs`` (the GN's),
    ``arm`` and ``chosen_from``."""
    rule = params.get("graph_threshold", "end_to_end")
    if rule not in GRAPH_RULES:
        raise ValueError(f"graph_threshold must be one of {', '.join(GRAPH_RULES)}; got {rule!r}")
    given = params.get("score_threshold")
    detector = detected.info["rgb"]
    held = detector.get("held_out_box_f1")
    box_rule = float(held["threshold"]) if held else 0.5
    families = [f for f in main.scores if main.has(f, arm)]
    sources = [a for a in chosen_from if all(main.has(f, a) for f in families)] or [arm]
    grids = {f: graph_grid(box_rule) for f in families}
    swept = nb.run_jobs({a: main.sweeps(grids, nb.jobs, a) for a in sources})
    by_arm = {f: [np.mean([s["val_f1"] for s in swept[a][f]], axis=0) for a in sources] for f in families}
    choice = {f: choose_graph_threshold(grids[f], by_arm[f], box_rule) for f in families}
    at = {"box_f1": {f: box_rule for f in families}, "end_to_end": {f: choice[f]["threshold"] for f in families}}
    if given is not None:
        at["given"] = {f: float(given) for f in families}
    chosen = "given" if given is not None else rule
    # one batch of jobs: every ground-truth-trained run at the chosen threshold, the GN's also at the others
    arms_of = {name: None if name == chosen else (arm,) for name in at}
    outputs = nb.run_jobs({name: main.rescoring(t, nb.jobs, arms_of[name]) for name, t in at.items()})
    scored = {name: main.rescored(outputs[name], arms_of[name]) for name in at}
    records = {f: records_at(r, at[chosen][f]) if f in at[chosen] else r for f, r in detected.records["rgb"].items()}
    info = {}
    for f in families:
        entries = {name: threshold_entry(scored[name].scores[f][arm], records_at(detected.records["rgb"][f], t[f]),
                                         t[f]) for name, t in at.items()}
        info[f] = {"rule": rule, "chosen": chosen, "threshold": float(at[chosen][f]), "box_f1": entries["box_f1"],
                   "end_to_end": entries["end_to_end"], "given": entries.get("given"), "grid": grids[f],
                   "val_f1_by_threshold": choice[f]["val_f1_by_threshold"],
                   "val_f1_by_threshold_runs": {a: [list(map(float, s["val_f1"])) for s in swept[a][f]]
                                                for a in sources},
                   "runs": len(swept[arm][f]) if arm in swept else 0, "arm": arm, "chosen_from": list(sources)}
    return ChosenThreshold(info=info, thresholds={f: float(at[chosen][f]) for f in families}, main=scored[chosen],
                          records=records)


def graph_threshold_table(info: Mapping[str, dict]) -> str:
    """``metrics["graph_threshold"]`` as a table: per family, each rule's threshold (the chosen one
    marked), the GN runs' mean end-to-end F1 on validation and on test, the detector's box F1 on validation and test, the test scenes' obstructed recall and kept
    boxes per image."""
    from ...style import markdown_table

    cell = lambda v: "—" if v is None else f"{v:.3f}"
    rows = []
    for family, g in info.items():
        for name in ("box_f1", "end_to_end", "given"):
            e = g.get(name)
            if e is None:
                continue
            rows.append([family, RULE_NAMES[name] + (" **(chosen)**" if name == g["chosen"] else ""),
                         f"{e['threshold']:g}", cell(e["val_end_to_end_f1"]), cell(e["end_to_end_f1"]),
                         cell(e["val_box_f1"]), cell(e["box_f1"]), cell(e["obstructed_recall"]),
                         f"{e['kept_per_image']:.1f}"])
    return markdown_table(["family", "rule", "score threshold", "end-to-end F1, validation (GN)",
                           "end-to-end F1, test (GN)", "box F1, validation", "box F1, test",
                           "obstructed recall, test", "boxes kept per image, test"], rows)


def graph_threshold_lines(info: Mapping[str, dict]) -> str:
    """Per family, the mean validation F1 with the detector's boxes at each threshold of the grid of
    the models the end-to-end rule chose from (each model's mean over its runs, then their mean)."""
    return "\n".join(f"- `{family}` ({g['runs']} run(s) each of {', '.join(g['chosen_from'])}): " + ", ".join(
        f"{t:g}: {v:.3f}" for t, v in zip(g["grid"], g["val_f1_by_threshold"])) for family, g in info.items())
