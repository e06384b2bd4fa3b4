"""What notebook 08 reports, computed from its series of estimates and the truth's close calls: the
events' scores with their intervals, where the close calls are, and their anticipation. The
notebook holds the narrative, the calls, the tables and the plots.

``series[split][estimator][run][sequence]`` is a list of ``(series, vehicle_of_track)`` draws (one
per noise draw, :func:`~.pipeline.noisy_series`), ``truths[split][sequence]`` the truth's close
calls and ``splits[split][sequence]`` the ``(traffic, detections)`` of the sequence.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ...stats import Estimate, estimate, f1_from_counts, family_confidence
from .anticipation import (LEADS_S, compare_pooled, fit_logistic, learned, merge, onset_candidates, pooled,
                           training_set, ttc_then_distance)
from .location import agreement_from_counts, error_at_closest_approach
from .pipeline import ESTIMATORS, average_precision, cell_counts, count_ratio, event_counts, roc_auc, smooth

# the predictors of the onsets: the learned one, its control, and each estimator's TTC rule
PREDICTORS = ("learned", "ttc_then_distance", *ESTIMATORS)
PRIMARY_AHEAD = "learned_vs_distance_module_1"  # the anticipation claim's primary comparison


def mean_f1(counts) -> float:
    """The runs' mean event F1 of ``(runs, sequences, 3)`` counts (0/0 counts as 1, as ``compare_f1``)."""
    return float(f1_from_counts(counts).mean())


def validation_thresholds(counts_at: Callable[[str, float], np.ndarray], grid: Sequence[float]) -> dict[str, float]:
    """Per estimator, the TTC threshold of ``grid`` with the best mean event F1 on the validation
    sequences (``counts_at(estimator, threshold)``: their counts); the first of equals."""
    return {est: float(grid[int(np.argmax([mean_f1(counts_at(est, t)) for t in grid]))]) for est in ESTIMATORS}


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


def event_rows(events: dict, labels: dict[str, str], at_grid_end: Sequence[str]) -> list[list]:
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


def location_scores(series: dict, truths: list, sequences: list, thresholds: dict[str, float],
                    located: Sequence[str], runs: int, extent) -> dict:
    """Where each estimator of ``located`` puts the close calls of the test sequences (``series``:
    ``series["test"]``, by estimator; ``truths`` and ``sequences``: the test split's): its map's
    agreement with the truth's, the exposure map's agreement, their difference (``excess``) and the
    location error at the true closest approach, each with its interval over runs and sequences;
    and the smoothed maps (``"maps"``: per estimator, and ``"truth"``, ``"exposure"``: the
    oracle's detected pairs' midpoints). Returns ``{"location": ..., "maps": ...}``."""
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
    """``{(predictor, lead): candidates[run][sequence]}`` on the test sequences for every predictor of
    :data:`PREDICTORS`: each estimator's TTC rule, the learned predictor (one logistic regression per
    module seed and lead, fitted on the training sequences) and its control, the module's TTC with
    ties broken by its distance (not learned). Each run's noise draws are pooled."""
    def candidates(name, est, lead):
        def one(r, i):
            return merge([onset_candidates(s, truths[name][i], vt, splits[name][i][0].times, lead,
                                           features=est == "distance_module") for s, vt in series[name][est][r][i]])
        return [[one(r, i) for i in range(len(splits[name]))] for r in range(runs)]

    onsets = {(est, lead): candidates("test", est, lead) for est in ESTIMATORS for lead in leads}
    for lead in leads:
        train = candidates("train", "distance_module", lead)
        fitted = [fit_logistic(*training_set(train[r])) for r in range(runs)]
        module = onsets[("distance_module", lead)]
        onsets[("learned", lead)] = [[learned(c, fitted[r]) for c in module[r]] for r in range(runs)]
        onsets[("ttc_then_distance", lead)] = [[ttc_then_distance(c) for c in run] for run in module]
    return onsets


def anticipation_scores(onsets: dict, runs: int, items: int, leads: Sequence[float] = LEADS_S) -> dict:
    """Per predictor and lead (``"<lead>"``): AUC and AP with their intervals over runs and
    sequences (:func:`thesislib.stats.estimate`)."""
    out = {}
    for p in PREDICTORS:
        out[p] = {}
        for lead in leads:
            auc, ap = (estimate(pooled(onsets[(p, lead)], m), runs, items) for m in (roc_auc, average_precision))
            out[p][f"{lead:g}"] = {"auc": auc.value, "ap": ap.value, "auc_interval": [auc.low, auc.high],
                                   "ap_interval": [ap.low, ap.high]}
    return out


def ahead_comparisons(onsets: dict, effects: dict, leads: Sequence[float] = LEADS_S) -> tuple[dict, float]:
    """The learned predictor against each rule, by the log of their APs' ratio: at 1 s against every
    rule, at every lead against the distance module's TTC. :data:`PRIMARY_AHEAD` at 95 %, the others
    one Bonferroni family. Returns the comparisons and the family's confidence."""
    ahead = {f"learned_vs_{est}_{lead:g}": (est, lead) for lead in leads for est in ("ttc_then_distance", *ESTIMATORS)
             if lead == 1.0 or est == "distance_module"}
    family = family_confidence(len(ahead) - 1)
    return {key: compare_pooled(onsets[("learned", lead)], onsets[(est, lead)], average_precision,
                                confidence=0.95 if key == PRIMARY_AHEAD else family, scale="log_ratio", **effects)
            for key, (est, lead) in ahead.items()}, family


def _interval(d: dict, digits: int = 2) -> str:
    return f"{d['value']:.{digits}f} [{d['low']:.{digits}f}, {d['high']:.{digits}f}]"


def location_rows(location: dict, labels: dict[str, str]) -> list[list]:
    """The rows of the location table: the three agreements and the location error, with intervals."""
    return [[labels[e], *(_interval(v[k]) for k in ("agreement", "exposure_agreement", "excess")),
             _interval(v["error_m"], 1)] for e, v in location.items()]


def _name(predictor: str, labels: dict[str, str]) -> str:
    return labels.get(predictor, predictor.replace("_", " "))


def anticipation_rows(anticipation: dict, base_rate: dict, labels: dict[str, str],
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
