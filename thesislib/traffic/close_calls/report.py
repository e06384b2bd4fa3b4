"""What notebook 08 reports, computed from its series of estimates and the truth's close calls: the
splits' sizes, the thresholds chosen on validation, the events' scores and comparisons with their
intervals, where the close calls are, and their anticipation; and the rows of its tables. The
notebook holds the narrative, the calls and the tables' headers; its figures are
:mod:`~thesislib.traffic.close_calls.figures`'.

``series[split][estimator][run][sequence]`` is a list of ``(series, vehicle_of_track)`` draws (one
per noise draw, :func:`~.pipeline.noisy_series`; :func:`~.experiment.split_series`),
``truths[split][sequence]`` the truth's close calls and ``splits[split][sequence]`` the
``(traffic, detections)`` of the sequence (an :class:`~.experiment.Splits` holds both). Onset
candidates are keyed ``onsets[predictor][lead]`` (:func:`onset_sets`).
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ...stats import Comparison, Estimate, compare_f1, estimate, f1_from_counts, family_confidence
from .anticipation import (LEADS_S, WARNING_RECALL, base_rate, compare_pooled, false_warnings_per_hour,
                           fit_logistic, learned, merge, no_ttc_share, onset_candidates, pooled, training_set,
                           ttc_then_distance)
from .location import agreement_from_counts, error_at_closest_approach
from .pipeline import (ESTIMATORS, average_precision, cell_counts, count_ratio, event_counts, roc_auc, run_counts,
                       smooth)

# the predictors of the onsets: the learned one, its control, and each estimator's TTC rule
PREDICTORS = ("learned", "ttc_then_distance", *ESTIMATORS)
PRIMARY_AHEAD = "learned_vs_ttc_then_distance_1"  # the anticipation claim's primary comparison (issue 49)
REVISED_AHEAD = "learned_vs_distance_module_1"  # its primary before issue 49: against the module's TTC rule
LABELS = {"distance_module": "distance module", "homography": "homography", "pixel_gap": "pixel gap",
          "oracle": "oracle"}  # the estimators as the tables and figures name them
KINDS = ("crossing", "same approach", "merging")  # the kinds of true close calls
# the grid of TTC thresholds (s) that each estimator's is chosen from: fine below 0.25 s
TTC_GRID = np.round(np.concatenate([[0.1, 0.15, 0.2], np.arange(0.25, 4.01, 0.25)]), 2)
LOCATED = tuple(e for e in ESTIMATORS if e != "pixel_gap")  # the pixel gap has no ground position
PLAN_HALF_M = 30.0  # the maps cover the crossing's centre +- this, as far as the truth's zone reaches
MIN_TEST_EVENTS = 100  # true close calls that an event F1's interval needs to tell 0.1 apart
MIN_VALIDATION_EVENTS = 50  # true close calls that the thresholds and the learned predictor are fitted on


def plan_extent() -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` of the plan that the maps and the plan figure cover (metres): the
    crossing's centre ``+-`` :data:`PLAN_HALF_M`."""
    from ..sim.scene import INTERSECTION

    x, y = (float(v) for v in INTERSECTION)
    return (x - PLAN_HALF_M, x + PLAN_HALF_M, y - PLAN_HALF_M, y + PLAN_HALF_M)


def data_metrics(splits) -> dict:
    """The results file's ``data``: per split of an :class:`~.experiment.Splits`, its sequences, true
    close calls and simulated hours."""
    return {name: {"sequences": len(seqs), "true_events": sum(len(t) for t in splits.truths[name]),
                   "hours": splits.hours[name]} for name, seqs in splits.sequences.items()}


def data_rows(splits) -> list[list]:
    """The rows of the splits' table: split, sequences, vehicles, detected vehicles per frame, true
    close calls, per hour, and how many of each of :data:`KINDS`."""
    rows = []
    for name, seqs in splits.sequences.items():
        events = [e for t in splits.truths[name] for e in t]
        kinds = {kind: sum(e["kind"] == kind for e in events) for kind in KINDS}
        rows.append([name, len(seqs), sum(tr.present.shape[1] for tr, _ in seqs),
                     f"{np.mean([len(d['frame']) / len(tr.times) for tr, d in seqs]):.1f}",
                     len(events), f"{len(events) / splits.hours[name]:.0f}",
                     ", ".join(f"{v} {k}" for k, v in kinds.items())])
    return rows


def too_few_true_events(data: dict, profile: str) -> str | None:
    """The warning when the test split of ``data`` (:func:`data_metrics`) holds fewer true close calls
    than :data:`MIN_TEST_EVENTS`, or the validation split fewer than :data:`MIN_VALIDATION_EVENTS`, at
    a profile but ``smoke``; ``None`` otherwise."""
    if profile == "smoke":
        return None
    said = []
    n = data["test"]["true_events"]
    if n < MIN_TEST_EVENTS:
        said.append(f"only {n} true close calls in the test sequences, fewer than the {MIN_TEST_EVENTS} that an event "
                    "F1's interval needs to tell 0.1 apart: raise n_test_sequences")
    v = data.get("validation", {}).get("true_events")
    if v is not None and v < MIN_VALIDATION_EVENTS:
        said.append(f"only {v} true close calls in the validation sequences, fewer than the {MIN_VALIDATION_EVENTS} "
                    "that the thresholds and the learned predictor are fitted on: raise n_val_sequences")
    return "; ".join(said) or None


def mean_f1(counts) -> float:
    """The runs' mean event F1 of ``(runs, sequences, 3)`` counts (0/0 counts as 1, as ``compare_f1``)."""
    return float(f1_from_counts(counts).mean())


def validation_thresholds(counts_at: Callable[[str, float], np.ndarray], grid: Sequence[float]) -> dict[str, float]:
    """Per estimator, the TTC threshold of ``grid`` with the best mean event F1 on the validation
    sequences (``counts_at(estimator, threshold)``: their counts); the first of equals."""
    return {est: float(grid[int(np.argmax([mean_f1(counts_at(est, t)) for t in grid]))]) for est in ESTIMATORS}


def split_counts(series: dict, splits, name: str, estimator: str, ttc_s: float) -> np.ndarray:
    """``(runs, sequences, 3)``: each run's ``[tp, fp, fn]`` of ``estimator`` on every sequence of the
    split ``name`` at threshold ``ttc_s`` (:func:`~.pipeline.run_counts`; ``splits``: an
    :class:`~.experiment.Splits`)."""
    return run_counts(series[name][estimator], splits.truths[name], splits.sequences[name], ttc_s)


def thresholds_and_counts(series: dict, splits, grid: Sequence[float] = TTC_GRID
                          ) -> tuple[dict[str, float], list[str], dict[str, np.ndarray]]:
    """Each estimator's TTC threshold chosen on the validation split (:func:`validation_thresholds`
    from ``grid``), the estimators whose threshold lies at an end of the grid (a wider grid might do
    better), and each estimator's counts on the test split at its threshold (:func:`split_counts`)."""
    thresholds = validation_thresholds(lambda est, t: split_counts(series, splits, "validation", est, t), grid)
    test_counts = {est: split_counts(series, splits, "test", est, thresholds[est]) for est in ESTIMATORS}
    at_grid_end = [est for est, t in thresholds.items() if t in (grid[0], grid[-1])]
    return thresholds, at_grid_end, test_counts


def count_error_per_hour(counts: np.ndarray, hours_per_item: float) -> Callable:
    """``statistic(runs, items)`` for :func:`thesislib.stats.estimate`: estimated minus true close
    calls per hour of the items' traffic (``hours_per_item``: the hours of one sequence's draws),
    averaged over the runs."""
    def per_hour(runs, items):
        return np.mean([(counts[r][items][:, :2].sum() - counts[r][items][:, [0, 2]].sum())
                        / (len(items) * hours_per_item) for r in runs])
    return per_hour


def event_scores(test_counts: dict[str, np.ndarray], thresholds: dict[str, float], runs: int,
                 hours_per_item: float) -> dict:
    """Per estimator (``test_counts``: ``(runs, sequences, 3)``): precision, recall and count error
    per hour with their intervals (:func:`thesislib.stats.estimate`, runs and sequences), the mean
    event F1, the threshold, and how many runs predicted no close call at all (their precision is
    undefined)."""
    out = {}
    for est, c in test_counts.items():
        items = len(c[0])
        out[est] = {"precision": estimate(count_ratio(c, 0, [0, 1]), runs, items).as_dict(),
                    "recall": estimate(count_ratio(c, 0, [0, 2]), runs, items).as_dict(),
                    "count_error": estimate(count_error_per_hour(c, hours_per_item), runs, items).as_dict(),
                    "f1": mean_f1(c), "threshold_s": thresholds[est],
                    "runs_without_predictions": int(sum(c[r][:, :2].sum() == 0 for r in range(runs)))}
    return out


def event_rows(events: dict, labels: dict[str, str] = LABELS, at_grid_end: Sequence[str] = ()) -> list[list]:
    """The rows of the events' table: estimator, threshold, precision, recall, F1, count error."""
    rows = []
    for est, e in events.items():
        p, err = e["precision"], e["count_error"]
        precision = "undefined" if not np.isfinite(p["value"]) else str(Estimate(**p))
        rows.append([labels[est], f"{e['threshold_s']:g} s" + (" (grid end)" if est in at_grid_end else ""),
                     f"{precision} ({e['runs_without_predictions']} run(s) without predictions)",
                     str(Estimate(**e["recall"])), f"{e['f1']:.2f}",
                     f"{err['value']:+.0f} [{err['low']:+.0f}, {err['high']:+.0f}]"])
    return rows


def event_comparisons(test_counts: dict[str, np.ndarray], effects: dict) -> tuple[dict[str, Comparison], float]:
    """The event F1's comparisons on the test counts (:func:`thesislib.stats.compare_f1`, paired by run
    and sequence, with the claim's ``effects``): the claim's primary one, the distance module against
    the homography, at 95 %; the module against the pixel gap and the oracle against the module, one
    family at the Bonferroni level. Returns the comparisons and the family's confidence."""
    family = family_confidence(2)
    return {"module_vs_homography": compare_f1(test_counts["distance_module"], test_counts["homography"], **effects),
            "module_vs_pixel_gap": compare_f1(test_counts["distance_module"], test_counts["pixel_gap"],
                                              confidence=family, **effects),
            "oracle_vs_module": compare_f1(test_counts["oracle"], test_counts["distance_module"], confidence=family,
                                           **effects)}, family


def comparison_rows(comparisons: dict[str, Comparison]) -> list[list]:
    """The rows of a comparisons' table: the comparison in words, and its effect, interval and verdict."""
    return [[k.replace("_vs_", " vs ").replace("_", " "), str(c)] for k, c in comparisons.items()]


def location_scores(series: dict, truths: list, sequences: list, thresholds: dict[str, float], runs: int,
                    located: Sequence[str] = LOCATED, extent=None) -> dict:
    """Where each estimator of ``located`` puts the close calls of the test sequences (``series``:
    ``series["test"]``, by estimator; ``truths`` and ``sequences``: the test split's): its map's
    agreement with the truth's, the exposure map's agreement, their difference (``excess``) and the
    location error at the true closest approach, each with its interval over runs and sequences;
    and the smoothed maps over ``extent`` (default :func:`plan_extent`; ``"maps"``: per estimator,
    and ``"truth"``, ``"exposure"``: the oracle's detected pairs' midpoints). Returns
    ``{"location": ..., "maps": ...}``."""
    extent = plan_extent() if extent is None else extent
    n = len(sequences)
    counts_of = lambda points: cell_counts(points, extent)
    truth_cells = [counts_of([e["xy"] for e in truths[i]]) for i in range(n)]
    exposure_cells = [counts_of([xy for s in series["oracle"][0][i][0][0] for xy in s["xy"]]) for i in range(n)]
    maps = {"truth": smooth(sum(truth_cells)), "exposure": smooth(sum(exposure_cells))}
    location = {}
    for est in located:
        placed = [[[event_counts(s, vt, truths[i], sequences[i][0].times, thresholds[est])[1:]
                    for s, vt in series[est][r][i]] for i in range(n)] for r in range(runs)]
        cells = [[counts_of([e["xy"] for events, _ in placed[r][i] for e in events]) for i in range(n)]
                 for r in range(runs)]
        agreement = _agreement(cells, truth_cells, exposure_cells)
        location[est] = {key: estimate(lambda r, i, key=key: agreement(r, i, key), runs, n).as_dict()
                         for key in ("agreement", "exposure_agreement", "excess")}
        location[est]["error_m"] = estimate(_error(series[est], placed, truths, sequences), runs, n).as_dict()
        maps[est] = smooth(sum(sum(row) for row in cells))
    return {"location": location, "maps": maps}


def _agreement(cells, truth_cells, exposure_cells) -> Callable:
    """``statistic(runs, items, key)``: the runs' mean of one number of
    :func:`~.location.agreement_from_counts` over the items' cells; each subset computed once."""
    seen = {}

    def over_exposure(runs, items, key):
        subset = (tuple(runs), tuple(items))
        if subset not in seen:
            truth, exposure = sum(truth_cells[i] for i in items), sum(exposure_cells[i] for i in items)
            seen[subset] = [agreement_from_counts(sum(cells[r][i] for i in items), truth, exposure) for r in runs]
        return np.mean([m[key] for m in seen[subset]])
    return over_exposure


def _error(series, placed, truths, sequences) -> Callable:
    """``statistic(runs, items)``: each run's mean location error over its matched events, averaged
    over the runs (``nan`` when a run matched none)."""
    def error(runs, items):
        per_run = [[x for i in items for (s, _), (events, matches) in zip(series[r][i], placed[r][i])
                    for x in error_at_closest_approach(s, events, matches, truths[i], sequences[i][0].times)]
                   for r in runs]
        return np.mean([np.mean(e) for e in per_run]) if all(per_run) else np.nan
    return error


def onset_sets(series: dict, truths: dict, splits: dict, runs: int, leads: Sequence[float] = LEADS_S) -> dict:
    """``{predictor: {lead: candidates[run][sequence]}}`` on the test sequences for every predictor of
    :data:`PREDICTORS`: each estimator's TTC rule, the learned predictor (one logistic regression per
    module seed and lead, fitted on the validation sequences, whose estimates come from a module
    that never trained on them) and its control, the module's TTC with ties broken by its distance
    (not learned). Each run's noise draws are pooled."""
    def candidates(name, est, lead):
        def one(r, i):
            return merge([onset_candidates(s, truths[name][i], vt, splits[name][i][0].times, lead,
                                           features=est == "distance_module") for s, vt in series[name][est][r][i]])
        return [[one(r, i) for i in range(len(splits[name]))] for r in range(runs)]

    onsets = {p: {} for p in PREDICTORS}
    for est in ESTIMATORS:
        for lead in leads:
            onsets[est][lead] = candidates("test", est, lead)
    for lead in leads:
        fit_on = candidates("validation", "distance_module", lead)
        fitted = [fit_logistic(*training_set(fit_on[r])) for r in range(runs)]
        module = onsets["distance_module"][lead]
        onsets["learned"][lead] = [[learned(c, fitted[r]) for c in module[r]] for r in range(runs)]
        onsets["ttc_then_distance"][lead] = [[ttc_then_distance(c) for c in run] for run in module]
    return onsets


def anticipation_scores(onsets: dict, runs: int, items: int, leads: Sequence[float] = LEADS_S) -> dict:
    """Per predictor and lead (``"<lead>"``): AUC and AP with their intervals over runs and
    sequences (:func:`thesislib.stats.estimate`)."""
    out = {}
    for p in PREDICTORS:
        out[p] = {}
        for lead in leads:
            auc, ap = (estimate(pooled(onsets[p][lead], m), runs, items) for m in (roc_auc, average_precision))
            out[p][f"{lead:g}"] = {"auc": auc.value, "ap": ap.value, "auc_interval": [auc.low, auc.high],
                                   "ap_interval": [ap.low, ap.high]}
    return out


def anticipation_metrics(onsets: dict, runs: int, items: int, leads: Sequence[float] = LEADS_S) -> dict:
    """The results file's ``anticipation`` (:func:`anticipation_scores`), ``anticipation_base_rate``
    (per lead, the share of onsets among the candidates: AP's floor) and ``anticipation_no_ttc`` (per
    estimator and lead, the share of candidates without a finite TTC)."""
    return {"anticipation": anticipation_scores(onsets, runs, items, leads),
            "anticipation_base_rate": {f"{lead:g}": base_rate(onsets["distance_module"][lead]) for lead in leads},
            "anticipation_no_ttc": {est: {f"{lead:g}": no_ttc_share(onsets[est][lead]) for lead in leads}
                                    for est in ESTIMATORS}}


def ahead_comparisons(onsets: dict, effects: dict, leads: Sequence[float] = LEADS_S) -> tuple[dict, float]:
    """The learned predictor against each rule, by the log of their APs' ratio: at 1 s against every
    rule, at every lead against its control (the module's TTC, ties broken by its distance).
    :data:`PRIMARY_AHEAD` at 95 %, the others one Bonferroni family. Returns the comparisons and the
    family's confidence."""
    ahead = {f"learned_vs_{est}_{lead:g}": (est, lead) for lead in leads for est in ("ttc_then_distance", *ESTIMATORS)
             if lead == 1.0 or est == "ttc_then_distance"}
    family = family_confidence(len(ahead) - 1)
    return {key: compare_pooled(onsets["learned"][lead], onsets[est][lead], average_precision,
                                confidence=0.95 if key == PRIMARY_AHEAD else family, scale="log_ratio", **effects)
            for key, (est, lead) in ahead.items()}, family


def warning_scores(onsets: dict, runs: int, items: int, hours_per_item: float, lead: float = 1.0,
                   recall: float = WARNING_RECALL) -> dict:
    """Per predictor, at ``lead``: the false warnings per hour of test traffic when its threshold finds
    a share ``recall`` of the onsets (:func:`~.anticipation.false_warnings`), with its interval over
    runs and sequences (:func:`thesislib.stats.estimate`); ``hours_per_item``: one test sequence's
    hours times its noise draws."""
    out = {}
    for p in PREDICTORS:
        e = estimate(false_warnings_per_hour(onsets[p][lead], hours_per_item, recall), runs, items)
        out[p] = {"per_hour": e.value, "interval": [e.low, e.high], "recall": float(recall), "lead_s": float(lead)}
    return out


def warning_rows(warnings: dict, labels: dict[str, str] = LABELS) -> list[list]:
    """Per predictor: false warnings per hour [interval] at the fixed recall."""
    return [[_name(p, labels), f"{w['per_hour']:.1f} [{w['interval'][0]:.1f}, {w['interval'][1]:.1f}]"]
            for p, w in warnings.items()]


FIRST_DECLARED_EFFECT = 0.05  # the anticipation claim's δ as first declared: AP points, before it was revised


def first_declared(onsets: dict, lead: float = 1.0) -> Comparison:
    """The anticipation claim's primary comparison (the learned predictor against the distance
    module's TTC rule at ``lead``) on the scale first declared: the difference of their APs, with
    δ = :data:`FIRST_DECLARED_EFFECT` AP points."""
    return compare_pooled(onsets["learned"][lead], onsets["distance_module"][lead], average_precision,
                          smallest_effect=FIRST_DECLARED_EFFECT)


def _interval(d: dict, digits: int = 2) -> str:
    return f"{d['value']:.{digits}f} [{d['low']:.{digits}f}, {d['high']:.{digits}f}]"


def location_rows(location: dict, labels: dict[str, str] = LABELS) -> list[list]:
    """The rows of the location table: the three agreements and the location error, with intervals."""
    return [[labels[e], *(_interval(v[k]) for k in ("agreement", "exposure_agreement", "excess")),
             _interval(v["error_m"], 1)] for e, v in location.items()]


def _name(predictor: str, labels: dict[str, str]) -> str:
    return labels.get(predictor, predictor.replace("_", " "))


def anticipation_rows(anticipation: dict, base_rate: dict, labels: dict[str, str] = LABELS,
                      leads: Sequence[float] = LEADS_S) -> list[list]:
    """Per predictor, AP [interval] / AUC at each lead, and the base rate of onsets (AP's floor)."""
    def cell(d):
        return f"{d['ap']:.3f} [{d['ap_interval'][0]:.3f}, {d['ap_interval'][1]:.3f}] / AUC {d['auc']:.3f}"
    return ([[_name(p, labels)] + [cell(by[f"{lead:g}"]) for lead in leads] for p, by in anticipation.items()]
            + [["base rate of onsets (AP's floor)"] + [f"{base_rate[f'{lead:g}']:.4f}" for lead in leads]])


def ahead_rows(comparisons: dict) -> list[list]:
    """Per comparison of :func:`ahead_comparisons`: ln of the AP ratio with its verdict, and the ratio."""
    return [[k.replace("_", " "), str(c), f"×{np.exp(c.effect):.2f} [×{np.exp(c.low):.2f}, ×{np.exp(c.high):.2f}]"]
            for k, c in comparisons.items()]
