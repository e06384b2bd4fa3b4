"""Notebook 03's arms compared (:data:`~thesislib.binpicking.relations.arms.ARMS`): every arm's
scores, each arm that learned from detections against its model's ground-truth-trained arm (as a
difference of F1, or on the scale of the log of their ratio, :func:`compare_f1_log_ratio`), and the
end-to-end headline of each family (the best arm chosen on validation)."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ...stats import EXPLORATORY, Comparison, compare_f1, estimate, f1_from_counts, family_confidence, verdict
from ..relations import arms as arm_table  # read when called: the one table of arms
from ..relations.arms import Arm, arm_name

# the arm whose comparison with its ground-truth-trained arm is the first claim's primary one (first family)
PRIMARY_ARM = "gn/detections"
# the arms whose comparisons are primaries of their own claims on the first family, each at 95 %: the GN
# trained on detections and the GN trained on ground truth and detections together (the mix)
PRIMARY_ARMS = ("gn/detections", "gn/mix")
SCALES = ("difference", "log_ratio")


def _pooled_f1(counts: np.ndarray, runs, items) -> np.ndarray:
    """Each of ``runs``' F1 of its counts pooled over ``items`` (:func:`thesislib.stats.f1_from_counts`)."""
    return f1_from_counts(counts[np.ix_(np.asarray(runs), np.asarray(items))])


def compare_f1_log_ratio(expected_better, expected_worse, *, confidence: float = 0.95,
                         smallest_effect: float | None = None, thesis_effect: float | None = None) -> Comparison:
    """:class:`thesislib.stats.Comparison` of two arms' F1 on the scale of the log of their ratio:
    each arm is ``(runs, items, 3)`` per-scene ``tp, fp, fn`` (run k of one paired with run k of the
    other: the same seed; the items: the same scenes); a run's F1 is that of its counts pooled over
    the scenes, the effect the mean over runs of ``ln(F1 of expected_better / F1 of
    expected_worse)`` (the scale of a score capped by what a detector finds, where 0.15 against 0.10
    is half as much again whatever the cap), its interval the two-way jackknife of
    :func:`thesislib.stats.estimate` over runs and scenes with ``run_mean`` (each run's value on all
    scenes and without each one), so the comparison records the three parts of its variance as
    :func:`thesislib.stats.compare_f1` does, for :func:`~thesislib.stats.power` and
    :func:`~thesislib.stats.runs_to_decide` (as notebook 08's ``compare_pooled`` with
    ``scale="log_ratio"``). δ and Δ are on the same log scale. A single run is exploratory. A run
    whose F1 is 0 in both arms counts as a ratio of 1 (the same score); one whose F1 is 0 in one arm
    only makes its log ratio infinite, and the effect with it (a results file stores it as ``None``),
    with an unbounded interval."""
    a, b = np.asarray(expected_better, dtype=float), np.asarray(expected_worse, dtype=float)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape != b.shape:
        raise ValueError(f"both arms need shape (runs, items, 3) of tp, fp, fn, the same runs and scenes; got "
                         f"{a.shape} and {b.shape}")
    runs, items = a.shape[:2]

    def effect(r, i) -> float:
        fa, fb = _pooled_f1(a, r, i), _pooled_f1(b, r, i)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where((fa == 0) & (fb == 0), 0.0, np.log(fa) - np.log(fb))  # both 0: the same score
        return float(np.mean(ratio))

    e = estimate(effect, runs, items, confidence, run_mean=True)
    said = verdict(e.low, e.high, smallest_effect, thesis_effect) if runs > 1 else EXPLORATORY
    dof = float(runs - 1) if runs > 1 and np.isfinite(e.low) else None
    # a run whose F1 is 0 in one arm only has no finite log ratio: flagged as failed (kept, never dropped)
    everything = np.arange(items)
    fa, fb = _pooled_f1(a, np.arange(runs), everything), _pooled_f1(b, np.arange(runs), everything)
    failed = tuple((arm, int(r), "F1 0 on the test scenes, so the log ratio is infinite")
                   for r in range(runs) for arm, mine, other in (("expected_better", fa, fb), ("expected_worse", fb, fa))
                   if mine[r] == 0 and other[r] > 0)
    return Comparison(e.value, e.low, e.high, runs, items, said, "jackknife", float(confidence), smallest_effect,
                      thesis_effect, dof, e.run_variance, e.item_variance, e.interaction_variance,
                      run_differences=e.run_values, failed_runs=failed)


def first_declared_detections(trained: Mapping[str, dict], family: str) -> dict | None:
    """The end-to-end primary as first declared (the last of ``claims.REVISIONS["detections_close_gap"]``,
    whose δ it takes): the GN trained on detections against the GN trained on ground truth as an F1
    *difference* with the detector's boxes on ``family``'s test scenes (runs and scenes paired,
    95 %); ``None`` where the arm did not run. Stored beside today's log-ratio reading, so that the
    page shows both."""
    from ...declarations import REVISIONS

    declared = REVISIONS["detections_close_gap"][-1]
    effects = {"smallest_effect": declared.smallest_effect, "thesis_effect": declared.thesis_effect}
    arms = trained.get(family, {}).get("arms", {})
    if arm_name("gn", "detections") not in arms:
        return None
    treated = np.array(arms[arm_name("gn", "detections")]["counts_pred"])
    control = np.array(arms[arm_name("gn", "gt")]["counts_pred"])[:len(treated)]
    return compare_f1(treated, control, **effects).as_dict()


def arm_scores(scores: list[dict]) -> dict:
    """One arm's runs (:func:`~.pipeline.run_scores` of each): validation and test F1 with the
    detector's boxes, test F1 with ground-truth boxes, and the per-scene test counts with the
    detector's boxes ``(runs, scenes, 3)``."""
    return {"val_pred_boxes": [s["pred"]["val_f1"] for s in scores], "test_pred_boxes": [s["pred"]["test_f1"] for s in scores],
            "test_gt_boxes": [s["gt"]["test_f1"] for s in scores],
            "counts_pred": np.stack([s["pred"]["counts"] for s in scores]).tolist()}


def family_arms(family: str, *runs) -> dict:
    """A family's arms, ``{arm name: arm_scores}``, in the order of
    :data:`~thesislib.binpicking.relations.arms.ARMS`, from the
    :class:`~thesislib.binpicking.pipeline.ArmRuns` ``runs`` (the main runs, those on detections):
    every arm of the table that ran on ``family``. Two sets of runs that hold the same arm (the RGB-D
    rows beside the main runs) are refused."""
    held = [name for r in runs for name in r.scores.get(family, {})]
    if len(set(held)) != len(held):
        raise ValueError(f"runs must hold each arm once; got {', '.join(held)} on {family}")
    scores = {name: s for r in runs for name, s in r.scores.get(family, {}).items()}
    return {a.name: arm_scores(scores[a.name]) for a in arm_table.ARMS if scores.get(a.name)}


def exploratory_arms(params: dict) -> tuple[str, ...]:
    """The arms of :data:`~thesislib.binpicking.relations.arms.ARMS` with fewer seeds than their
    comparisons need for a verdict (:meth:`~thesislib.binpicking.relations.arms.Arm.exploratory`):
    any arm on detections with a single run."""
    return tuple(a.name for a in arm_table.ARMS if a.exploratory(params))


def detection_comparisons(arms: dict, effects: dict, exploratory: Sequence[str] = (), primary: bool = True,
                          confidence: float | Mapping[str, float] = 0.95, scale: str = "difference",
                          effects_by_key: Mapping[str, dict] | None = None) -> dict:
    """Each arm that learned from detections against the ground-truth-trained arm of its model,
    F1 with the detector's boxes on the test scenes, runs paired by seed and scenes paired
    (``arms``: :func:`arm_scores` by :func:`arm_name`; ``effects``: the claim's δ and Δ, on the
    comparison's scale; ``effects_by_key``: another claim's δ and Δ for the comparisons it names, by
    key, such as ``"gn_mix_vs_gt"``). ``scale``: ``"difference"`` (of the two F1s,
    :func:`thesislib.stats.compare_f1`) or ``"log_ratio"`` (ln of their ratio,
    :func:`compare_f1_log_ratio`); each comparison records it under ``scale``. With ``primary``, the
    comparisons of :data:`PRIMARY_ARMS` (the GN on detections, the mix) are primaries of their own
    claims (95 % each); every other comparison is at ``confidence`` (the secondary family's
    Bonferroni level; a mapping gives each kind of training boxes its own, since each claim has its
    own family). The arms named in ``exploratory`` keep their numbers but get no verdict."""
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {', '.join(SCALES)}; got {scale!r}")
    out = {}
    for name, a in arms.items():
        row = arm_table.arm(name)
        if not row.learns_from_detections:
            continue
        key = comparison_key(row)
        counts = np.array(a["counts_pred"])
        family_level = confidence.get(row.training, 0.95) if isinstance(confidence, Mapping) else confidence
        level = 0.95 if primary and name in PRIMARY_ARMS else family_level
        reference = np.array(arms[arm_name(row.model, "gt")]["counts_pred"])[:len(counts)]
        judged = dict((effects_by_key or {}).get(key, effects))
        compared = compare_f1 if scale == "difference" else compare_f1_log_ratio
        c = compared(counts, reference, confidence=level, **judged).as_dict()
        out[key] = c | {"scale": scale} | ({"verdict": "exploratory"} if name in exploratory else {})
    return out


def comparison_key(row: Arm) -> str:
    """The key of an arm's comparison with its model's ground-truth-trained arm,
    ``"<model>_<training>_vs_gt"`` (``"gn_detections_vs_gt"``)."""
    return f"{row.model}_{row.training}_vs_gt"


def end_to_end(arms: dict, exploratory: Sequence[str], ceiling: float, detector: dict) -> dict:
    """A family's headline (``metrics["end_to_end"][family]``): ``best_arm``, the arm with the highest
    mean validation F1 with the detector's boxes among those with a verdict (never chosen on test),
    its mean test F1 with the detector's boxes and per-run values, the ground-truth-trained GN's
    mean test F1 with ground-truth boxes, the perfect module's ``ceiling`` on the same boxes, and the
    detector's ``obstructed_recall`` and ``ap50`` on the test scenes; and the two ratios the
    targets read (half the GT-box F1, 60 % of the ceiling)."""
    eligible = {arm: a for arm, a in arms.items() if arm not in exploratory}
    best = max(eligible, key=lambda arm: (np.mean(eligible[arm]["val_pred_boxes"]), arm))
    pred = float(np.mean(arms[best]["test_pred_boxes"]))
    gt = float(np.mean(arms[arm_name("gn", "gt")]["test_gt_boxes"]))
    return {"best_arm": best, "pred_box_f1": pred, "pred_box_f1_runs": list(arms[best]["test_pred_boxes"]),
            "gt_box_f1": gt, "ceiling": float(ceiling), "obstructed_recall": detector["obstructed_recall"],
            "ap50": detector["ap50"], "share_of_gt_box_f1": pred / gt if gt else None,
            "share_of_ceiling": pred / ceiling if ceiling else None}


def end_to_end_metrics(families: list[str], runs: Sequence, params: dict, effects: dict,
                       metrics: dict, scale: str = "log_ratio",
                       effects_by_key: Mapping[str, dict] | None = None) -> tuple[dict, dict]:
    """Notebook 03's ``metrics["detection_trained"]`` (per family: :func:`family_arms` of the
    :class:`~thesislib.binpicking.pipeline.ArmRuns` ``runs`` and :func:`detection_comparisons` on
    ``scale``, by default ln of the ratio of the two F1s, with the claims' δ and Δ ``effects`` and
    ``effects_by_key``) and ``metrics["end_to_end"]`` (:func:`end_to_end`, from the perfect module's
    F1 in ``metrics["trivial"]`` and the detector's scores in ``metrics["detector"]``, its obstructed
    recall at the graph's threshold where ``metrics["graph_threshold"]`` records one). The first
    family's comparisons of :data:`PRIMARY_ARMS` are primaries, each at 95 %; the other comparisons
    with a verdict are the secondary families of the two claims (Bonferroni), one per kind of
    training boxes (those on detections alone with ``detections_close_gap``, the mix with
    ``mix_closes_gap``)."""
    exploratory, trained, headline = exploratory_arms(params), {}, {}
    arms = {family: family_arms(family, *runs) for family in families}
    judged = [(family, name) for family, a in arms.items() for name in a
              if arm_table.arm(name).learns_from_detections and name not in exploratory]
    secondary = [arm_table.arm(name).training for family, name in judged
                 if not (families and family == families[0] and name in PRIMARY_ARMS)]
    level = {training: family_confidence(max(1, secondary.count(training))) for training in set(secondary)}
    for k, family in enumerate(families):
        trained[family] = {"arms": arms[family], "comparisons": detection_comparisons(
            arms[family], effects, exploratory, primary=k == 0, confidence=level, scale=scale,
            effects_by_key=effects_by_key)}
        detector = dict(metrics["detector"]["rgb"][family])
        graph = metrics.get("graph_threshold", {}).get(family)
        if graph is not None:  # the detector's boxes as the relationship modules receive them
            detector["obstructed_recall"] = graph[graph["chosen"]]["obstructed_recall"]
        headline[family] = end_to_end(arms[family], exploratory, metrics["trivial"][family]["pred"]["oracle"]["f1"],
                                      detector)
    return trained, headline
