"""Anticipating close calls on their onsets, and a learned predictor (notebook 08, beyond the thesis).

The question a warning system answers: from the frames up to ``t0`` only, will this pair of
vehicles *enter* a close call within the next ``lead_s`` seconds? Scoring the TTC at ``t0`` against
"in a close call at ``t0 + lead_s``" mostly rewards detecting close calls that are already under
way (for an event of 1.5 s, two thirds of its samples at a lead of 0.5 s are already below the
threshold at ``t0``), and the pairs that are never near each other pad the ROC curve with easy
negatives. So:

- **candidates** (:func:`onset_candidates`) at lead ``lead_s`` are the samples of every tracked pair
  at ``t0`` that is *not* in a true close call at ``t0``, with ``t0 + lead_s`` inside the sequence;
  they are the same for every estimator, since every estimator scores the same tracks;
- a candidate is **positive** when its pair is in a true close call at ``t0 + lead_s``, or one of
  its true close calls starts within ``(t0, t0 + lead_s]`` (a short one may end before
  ``t0 + lead_s``): an onset within the lead;
- an estimator's **TTC rule** scores a candidate by its estimated TTC at ``t0`` (lower is riskier,
  capped at 30 s); a candidate without a finite TTC (no collision course, or too few samples) gets
  the lowest score, one constant below every finite one in every sequence, and their share is
  reported;
- the **TTC-then-distance rule** (:func:`ttc_then_distance`), not learned, breaks the TTC rule's ties
  among the candidates without a finite TTC by the module's smoothed distance: the control for a
  learned predictor that might win by breaking those ties alone;
- the **learned predictor** (:func:`fit_logistic`) is a logistic regression on the recent history of
  the distance module's estimates of the pair (:data:`FEATURES`), fitted on the validation
  sequences (estimates of a module that never trained on them), one per module seed and lead;
- **average precision** is the primary score (the positives are rare, and AP, unlike AUC, is not
  inflated by easy negatives), with ROC AUC beside it and the base rate of onsets as AP's floor;
- **false warnings per hour** at a recall of onsets fixed before any run (:data:`WARNING_RECALL`,
  :func:`false_warnings`) say what a score means to whoever hears the warnings.
"""

from __future__ import annotations

import numpy as np
import torch

from ...arguments import number
from ...stats import EXPLORATORY, Comparison, estimate, verdict
from ..safety import causal_line

LEADS_S = (0.5, 1.0, 2.0)
FEATURES = ("distance_m", "closing_speed_0.5s", "closing_speed_1.5s", "smallest_distance_2s", "log_ttc", "has_ttc",
            "tracked_s")
_TTC_CAP_S = 30.0
NO_TTC_SCORE = -_TTC_CAP_S - 1.0  # the score of a candidate without a finite TTC, below every finite one


def _in_events(t: np.ndarray, spans) -> np.ndarray:
    inside = np.zeros(len(t), bool)
    for start, end in spans:
        inside |= (t >= start - 1e-9) & (t <= end + 1e-9)
    return inside


def _history_features(d: np.ndarray, ttc: np.ndarray, t: np.ndarray, group: np.ndarray) -> np.ndarray:
    """:data:`FEATURES` of every sample of the series of one sequence, concatenated (distances ``d``,
    TTC ``ttc``, times ``t``, ``group`` labelling each sample's series), from frames up to it only."""
    d = np.asarray(d, float)
    near, slope_near = causal_line(d, t, 0.5, group)
    near = np.where(np.isnan(near), d, near)  # a pair's first sample: its raw distance
    _, slope_far = causal_line(d, t, 1.5, group)
    smallest = d.copy()  # the smallest distance over the last 2 s, by lags while they stay within 2 s
    for k in range(1, len(d)):
        within = (group[k:] == group[:-k]) & (t[k:] - t[:-k] <= 2.0 + 1e-9)
        if not within.any():
            break
        smallest[k:] = np.fmin(smallest[k:], np.where(within, d[:-k], np.nan))
    ttc = np.asarray(ttc, float)
    finite = np.isfinite(ttc)
    log_ttc = np.log1p(np.where(finite, np.clip(ttc, 0.0, _TTC_CAP_S), _TTC_CAP_S))
    first = np.concatenate([[True], group[1:] != group[:-1]]) if len(group) else np.zeros(0, bool)
    tracked = np.minimum(t - t[np.maximum.accumulate(np.where(first, np.arange(len(t)), 0))], 3.0)
    x = np.column_stack([near, -slope_near, -slope_far, smallest, log_ttc, finite.astype(float), tracked])
    return np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0)


def onset_candidates(series: list[dict], truth: list[dict], vehicle_of_track: np.ndarray, times: np.ndarray,
                     lead_s: float, features: bool = False) -> dict:
    """The onset candidates of one sequence at lead ``lead_s`` through one estimator's ``series``
    (the module's doc): ``scores`` (``-TTC`` at ``t0``, the lowest value without a finite TTC),
    ``labels`` (an onset within the lead), ``defined`` (a finite TTC), ``key`` (track pair and
    frame, the same for every estimator), ``previous`` (the index of the same pair's candidate one
    frame earlier, -1 where that frame is no candidate: :func:`false_warnings`) and, with
    ``features``, the :data:`FEATURES` at ``t0``."""
    lead_s = number("lead_s", lead_s, low=0, open_low=True)
    step = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    shift = int(round(lead_s / step))
    spans = {}
    for g in truth:
        spans.setdefault(frozenset((g["a"], g["b"])), []).append((g["start"], g["end"]))
    lengths = np.array([len(s["frames"]) for s in series], np.int64)
    frames = np.concatenate([np.asarray(s["frames"], np.int64) for s in series]) if series else np.zeros(0, np.int64)
    group = np.repeat(np.arange(len(series)), lengths)
    t = times[frames]
    ahead = frames + shift < len(times)
    under_way, labels = np.zeros(len(frames), bool), np.zeros(len(frames), bool)
    t1 = times[np.minimum(frames + shift, len(times) - 1)]
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    for g, s in enumerate(series):  # only the pairs with a true close call have labels to set
        pair = frozenset((int(vehicle_of_track[s["tracks"][0]]), int(vehicle_of_track[s["tracks"][1]])))
        if pair not in spans:
            continue
        rows = slice(offsets[g], offsets[g + 1])
        starts = np.array([start for start, _ in spans[pair]])
        under_way[rows] = _in_events(t[rows], spans[pair])
        begins = ((starts[None] > t[rows, None] + 1e-9) & (starts[None] <= t1[rows, None] + 1e-9)).any(1)
        labels[rows] = _in_events(t1[rows], spans[pair]) | begins
    keep = ahead & ~under_way
    ttc = np.concatenate([np.asarray(s["ttc"], float) for s in series]) if series else np.zeros(0)
    defined = np.isfinite(ttc[keep])
    tracks = np.array([s["tracks"] for s in series], np.int64).reshape(-1, 2)
    # the candidate of the same series one frame before, where there is one (a warning that is on
    # there is not raised again here)
    position = np.cumsum(keep) - 1
    before = np.concatenate([[False], (group[1:] == group[:-1]) & (frames[1:] == frames[:-1] + 1)]) if len(frames) \
        else np.zeros(0, bool)
    earlier = np.flatnonzero(keep) - 1
    previous = np.where(before[keep] & keep[np.maximum(earlier, 0)], position[np.maximum(earlier, 0)], -1)
    out = {"scores": np.where(defined, -np.clip(ttc[keep], 0.0, _TTC_CAP_S), NO_TTC_SCORE), "labels": labels[keep],
           "defined": defined, "key": np.column_stack([tracks[group[keep]], frames[keep]]).astype(np.int64),
           "previous": previous.astype(np.int64)}
    if features:
        d = np.concatenate([np.asarray(s["d"], float) for s in series]) if series else np.zeros(0)
        out["features"] = _history_features(d, ttc, t, group)[keep]
    return out


def ttc_then_distance(candidates: dict) -> dict:
    """The distance module's candidates scored by its TTC, ties among those without a finite TTC
    broken by its smoothed distance (nearer is riskier), all still below every finite TTC: a rule,
    not learned."""
    distance = np.clip(candidates["features"][:, FEATURES.index("distance_m")], 0.0, 999.0)
    scores = np.where(candidates["defined"], candidates["scores"], NO_TTC_SCORE - distance / 1000.0)
    return {**candidates, "scores": scores}


def fit_logistic(x: np.ndarray, y: np.ndarray, l2: float = 1e-3, iterations: int = 200) -> dict:
    """A logistic regression of ``y`` (0/1) on standardised ``x`` ``(n, k)`` with an L2 penalty
    ``l2`` on the weights, fitted by L-BFGS in float64 on the CPU (deterministic): ``mean``,
    ``scale``, ``weights``, ``bias`` (numpy). Without both classes the weights are 0 and the bias is
    the log-odds of the base rate (clipped)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.ndim != 2 or len(x) != len(y):
        raise ValueError(f"x must have shape (n, k) and y shape (n,), got {x.shape} and {y.shape}")
    number("l2", l2, low=0)
    mean, scale = x.mean(0) if len(x) else np.zeros(x.shape[1]), x.std(0) if len(x) else np.ones(x.shape[1])
    scale = np.where(scale > 0, scale, 1.0)
    rate = float(np.clip(y.mean() if len(y) else 0.5, 1e-4, 1 - 1e-4))
    if len(y) == 0 or y.min() == y.max():
        return {"mean": mean, "scale": scale, "weights": np.zeros(x.shape[1]), "bias": float(np.log(rate / (1 - rate)))}
    xs = torch.as_tensor((x - mean) / scale, dtype=torch.float64)
    ys = torch.as_tensor(y, dtype=torch.float64)
    w = torch.zeros(x.shape[1], dtype=torch.float64, requires_grad=True)
    b = torch.tensor(float(np.log(rate / (1 - rate))), dtype=torch.float64, requires_grad=True)
    optimiser = torch.optim.LBFGS([w, b], max_iter=iterations, line_search_fn="strong_wolfe")

    def closure():
        optimiser.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(xs @ w + b, ys) + l2 * (w @ w)
        loss.backward()
        return loss

    optimiser.step(closure)
    return {"mean": mean, "scale": scale, "weights": w.detach().numpy().copy(), "bias": float(b.detach())}


def logistic_scores(model: dict, x: np.ndarray) -> np.ndarray:
    """The fitted regression's log-odds of ``x`` ``(n, k)``: higher is riskier."""
    x = np.asarray(x, float).reshape(-1, len(model["weights"]))
    return (x - model["mean"]) / model["scale"] @ model["weights"] + model["bias"]


def learned(candidates: dict, model: dict) -> dict:
    """The same candidates scored by a fitted regression (:func:`fit_logistic`) of their features."""
    return {**candidates, "scores": logistic_scores(model, candidates["features"]),
            "defined": np.ones(len(candidates["labels"]), bool)}


def merge(parts: list[dict]) -> dict:
    """Several candidate sets of one sequence (a run's noise draws) as one: every field stacked."""
    if not parts:
        raise ValueError("parts must hold at least one candidate set")
    return {k: _stacked(parts, k) for k in parts[0]}


def _stacked(parts: list[dict], field: str) -> np.ndarray:
    """``field`` of every candidate set of ``parts`` stacked; ``previous`` indices moved with their set."""
    if field != "previous":
        return np.concatenate([p[field] for p in parts])
    starts = np.concatenate([[0], np.cumsum([len(p["labels"]) for p in parts])[:-1]])
    return np.concatenate([np.where(p[field] >= 0, p[field] + start, -1) for p, start in zip(parts, starts)])


def training_set(candidates: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """The features and labels of several sequences' candidates, stacked."""
    return (np.concatenate([c["features"] for c in candidates]) if candidates else np.zeros((0, len(FEATURES))),
            np.concatenate([c["labels"] for c in candidates]) if candidates else np.zeros(0, bool))


class _RankedCounts:
    """One run's candidates sorted once, reduced to what AP and ROC AUC need: for each group of tied
    scores that holds a positive, and each sequence, its candidates, positives and negatives in the
    group and up to its end. A subset of sequences is then a sum of rows, so a jackknife's hundreds
    of subsets cost no sort and no pass over the candidates (the same numbers as sorting each
    subset, ties included: the test compares them)."""

    def __init__(self, run: list[dict]):
        scores = np.concatenate([c["scores"] for c in run]) if run else np.zeros(0)
        labels = np.concatenate([c["labels"] for c in run]).astype(bool) if run else np.zeros(0, bool)
        item = np.repeat(np.arange(len(run)), [len(c["scores"]) for c in run])
        order = np.argsort(-scores, kind="stable")
        s, y, item = scores[order], labels[order], item[order]
        group = np.concatenate([[0], np.cumsum(np.diff(s) != 0)]) if len(s) else np.zeros(0, np.int64)
        scored = np.unique(group[y])  # the groups that hold a positive: the only ones AP and AUC sum over
        shape = (len(run), len(scored))
        self.seen, self.tp = np.zeros(shape), np.zeros(shape)  # up to each scored group's end
        self.positives, self.negatives, self.negatives_before = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        for i in range(len(run)):  # each sequence's groups, in order: counts by binary search
            mine = item == i
            pos, neg = group[mine & y], group[mine & ~y]
            self.seen[i] = np.searchsorted(group[mine], scored, side="right")
            self.tp[i] = np.searchsorted(pos, scored, side="right")
            self.positives[i] = self.tp[i] - np.searchsorted(pos, scored, side="left")
            self.negatives_before[i] = np.searchsorted(neg, scored, side="left")
            self.negatives[i] = np.searchsorted(neg, scored, side="right") - self.negatives_before[i]
        self.total_positives = np.bincount(item[y], minlength=len(run))
        self.total_negatives = np.bincount(item[~y], minlength=len(run))

    def average_precision(self, items) -> float:
        p = self.positives[items].sum(0)
        total = self.total_positives[items].sum()
        if not total:
            return float("nan")
        precision = self.tp[items].sum(0) / np.maximum(self.seen[items].sum(0), 1)
        return float(np.sum(precision * p) / total)

    def roc_auc(self, items) -> float:
        pos, neg = self.total_positives[items].sum(), self.total_negatives[items].sum()
        if not pos or not neg:
            return float("nan")
        below = neg - self.negatives_before[items].sum(0) - self.negatives[items].sum(0)
        return float(np.sum(self.positives[items].sum(0) * (below + 0.5 * self.negatives[items].sum(0))) / (pos * neg))


_RANKED = ("average_precision", "roc_auc")
_SORTED: list[tuple[list, list[_RankedCounts]]] = []  # the last few candidate sets sorted, by identity


def _counts_of(candidates) -> list[_RankedCounts]:
    """Each run's :class:`_RankedCounts`, made once for a candidate set that AP, AUC and several
    comparisons all score (the same list object: candidates are never changed in place)."""
    for seen, counts in _SORTED:
        if seen is candidates:
            return counts
    counts = [_RankedCounts(run) for run in candidates]
    _SORTED.append((candidates, counts))
    del _SORTED[:-16]
    return counts


def pooled(candidates, measure):
    """``statistic(runs, items)`` for :func:`thesislib.stats.estimate`: the mean over ``runs`` of
    ``measure(scores, labels)`` of the candidates of ``items`` (sequences) pooled, where
    ``candidates[r][i]`` is run ``r``'s candidates of sequence ``i``; ``nan`` where it is undefined
    (no positive, say), which makes the interval unbounded. For AP and ROC AUC each run's candidates
    are sorted once and kept as sums per sequence (:class:`_RankedCounts`)."""
    name = getattr(measure, "__name__", "")
    if name not in _RANKED:
        def statistic(runs, items):
            values = [measure(np.concatenate([candidates[r][i]["scores"] for i in items]),
                              np.concatenate([candidates[r][i]["labels"] for i in items])) for r in runs]
            return float(np.mean(values))
        return statistic
    counts = _counts_of(candidates)

    def statistic(runs, items):
        items = np.asarray(items, dtype=np.int64)
        return float(np.mean([getattr(counts[r], name)(items) for r in runs]))
    return statistic


def base_rate(candidates) -> float:
    """The share of positives among all candidates (the floor of average precision)."""
    labels = np.concatenate([c["labels"] for run in candidates for c in run])
    return float(labels.mean()) if len(labels) else float("nan")


def no_ttc_share(candidates) -> float:
    """The share of candidates without a finite TTC (scored lowest)."""
    defined = np.concatenate([c["defined"] for run in candidates for c in run])
    return float(1 - defined.mean()) if len(defined) else float("nan")



WARNING_RECALL = 0.5  # the recall of onsets at which false warnings are counted, fixed before any run


def _warning_threshold(positive_scores: np.ndarray, recall: float) -> float:
    """The ``ceil(recall * P)``-th highest of the ``P`` positive scores (``nan`` without one)."""
    if not len(positive_scores):
        return float("nan")
    return float(np.sort(positive_scores)[::-1][int(np.ceil(recall * len(positive_scores))) - 1])


def _raising_spans(candidates: dict) -> tuple[np.ndarray, np.ndarray]:
    """The negative candidates as the thresholds at which each raises a false warning: it does for
    every threshold ``τ`` with ``earlier < τ <= score`` (``earlier``: the same pair's score one frame
    before, ``-inf`` without one); ``(score, earlier)`` of those with such a ``τ``, each sorted."""
    scores, labels = np.asarray(candidates["scores"], float), np.asarray(candidates["labels"], bool)
    previous = np.asarray(candidates["previous"], np.int64)
    earlier = np.where(previous >= 0, scores[np.maximum(previous, 0)], -np.inf)
    can = ~labels & (earlier < scores)
    return np.sort(scores[can]), np.sort(earlier[can])


def _raised(spans: tuple[np.ndarray, np.ndarray], threshold: float) -> int:
    """How many of the spans of :func:`_raising_spans` hold ``threshold``: scores at or above it less
    earlier scores at or above it (an earlier score at or above it lies below its own score)."""
    score, earlier = spans
    return int((len(score) - np.searchsorted(score, threshold, "left"))
               - (len(earlier) - np.searchsorted(earlier, threshold, "left")))


def false_warnings(candidates: dict, recall: float = WARNING_RECALL) -> tuple[int, float]:
    """A warning system run on one predictor's ``candidates`` (pooled over sequences and draws) at the
    score threshold at which a share ``recall`` of the positive candidates scores at or above it (the
    ``ceil(recall * P)``-th highest positive score, so ties may find more). A warning is **raised** at
    a candidate that scores at or above the threshold while the same pair's candidate one frame
    earlier did not (or there was none); it is **false** when no close call begins within the lead
    there. Returns the false warnings raised and the threshold (``(0, nan)`` without a positive)."""
    recall = number("recall", recall, low=0, high=1, open_low=True)
    scores, labels = np.asarray(candidates["scores"], float), np.asarray(candidates["labels"], bool)
    threshold = _warning_threshold(scores[labels], recall)
    if threshold != threshold:
        return 0, threshold
    return _raised(_raising_spans(candidates), threshold), threshold


def false_warnings_per_hour(candidates, hours_per_item: float, recall: float = WARNING_RECALL):
    """``statistic(runs, items)`` for :func:`thesislib.stats.estimate`: the mean over ``runs`` of the
    false warnings (:func:`false_warnings` at ``recall``, the threshold set on the positives of
    ``items`` pooled) of the candidates of ``items`` (``candidates[r][i]``: run ``r``'s, sequence
    ``i``'s, its draws merged) per hour of traffic (``hours_per_item``: one sequence's hours times
    its draws). Each candidate set is reduced once to its positives' scores and its sorted raising
    spans, so that a jackknife's hundreds of subsets cost searches, not merges (the test compares
    both ways)."""
    recall = number("recall", recall, low=0, high=1, open_low=True)
    hours_per_item = number("hours_per_item", hours_per_item, low=0, open_low=True)
    positives = [[np.asarray(c["scores"], float)[np.asarray(c["labels"], bool)] for c in run] for run in candidates]
    spans = [[_raising_spans(c) for c in run] for run in candidates]

    def one(r, items):
        threshold = _warning_threshold(np.concatenate([positives[r][i] for i in items]), recall)
        raised = 0 if threshold != threshold else sum(_raised(spans[r][i], threshold) for i in items)
        return raised / (hours_per_item * len(items))

    def statistic(runs, items):
        return float(np.mean([one(r, items) for r in runs]))
    return statistic


SCALES = ("difference", "log_ratio")


def compare_pooled(better, worse, measure, *, smallest_effect: float | None = None, thesis_effect: float | None = None,
                   confidence: float = 0.95, scale: str = "difference"):
    """:class:`thesislib.stats.Comparison` of ``measure`` (AP, AUC) of two estimators on the same
    candidates, ``better[r][i]`` and ``worse[r][i]``: the effect is the mean over runs of the
    difference of their pooled scores (``scale="difference"``) or of the difference of their
    logarithms (``"log_ratio"``: ln of the ratio, the scale of a score whose floor is a small base
    rate, where 0.003 against 0.001 is three times better, not a negligible 0.002), its interval
    the two-way jackknife of :func:`thesislib.stats.estimate` over runs (module seeds, shared by
    both) and sequences, so the arms are paired by run and by sequence. A single run is
    exploratory. Both effects are means over runs of a per-run value, so the estimate takes each
    run's value on all sequences and without each one (``run_mean``), and the comparison records
    the three parts of its variance (run, sequence, run x sequence: the delete-one-run,
    delete-one-sequence and delete-both jackknifes of :mod:`thesislib.stats`' doc, whose
    expectations for a mean are σ²_run/R + σ²_e/(R·I), σ²_item/I + σ²_e/(R·I) and σ²_e/(R·I), and to
    first order for the pooled AP) for :func:`thesislib.stats.power` and
    :func:`thesislib.stats.runs_to_decide`."""
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {', '.join(SCALES)}; got {scale!r}")
    runs, items = len(better), len(better[0])
    if len(worse) != runs or len(worse[0]) != items:
        raise ValueError(f"both arms need the same runs and sequences: {runs} x {items} and {len(worse)} x "
                         f"{len(worse[0])}")
    a, b = pooled(better, measure), pooled(worse, measure)
    if scale == "difference":
        effect = lambda r, i: a(r, i) - b(r, i)
    else:  # the mean over runs of each run's log ratio (nan without positives: an unbounded interval)
        effect = lambda r, i: float(np.mean([np.log(a([k], i)) - np.log(b([k], i)) for k in r]))
    e = estimate(effect, runs, items, confidence, run_mean=True)
    said = verdict(e.low, e.high, smallest_effect, thesis_effect) if runs > 1 else EXPLORATORY
    dof = float(runs - 1) if runs > 1 and np.isfinite(e.low) else None
    return Comparison(e.value, e.low, e.high, runs, items, said, "jackknife", float(confidence), smallest_effect,
                      thesis_effect, dof, e.run_variance, e.item_variance, e.interaction_variance,
                      run_differences=e.run_values)
