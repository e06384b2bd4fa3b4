"""Comparisons of two arms (models, settings, estimators) with an effect, its interval and a verdict.

Every comparative claim of the book goes through :func:`compare` (scores) or :func:`compare_f1`
(edge counts). An arm is given as per-run scores, shape ``(runs,)``, or per-item scores, shape
``(runs, items)`` (scenes, frames, caps): runs are the training seeds, items the test cases, which
are the same for both arms. Both are samples, so the interval accounts for both.

**The method, and why.** With 3 to 10 runs per arm, the run-to-run spread is estimated from very
few values, and a percentile bootstrap over so few runs is too narrow (resampling 3 runs knows
nothing of the spread it has not seen; at 3 runs it says "agrees" on null data several times as
often as its nominal 2.5 %; ``method="bootstrap"`` is kept to show this). The default,
``method="jackknife"``, is a two-way jackknife with a Student-t interval:

- the effect ``θ`` is the difference of the two arms' scores on the full sample, each arm's score
  the mean over runs of its per-run score (the mean over items, or the F1 of the counts summed
  over items: the thesis's data-set F1 of that run);
- its variance is the sum of a delete-one-run jackknife (runs deleted from both arms together when
  ``paired``: the same seed in both; from each arm on its own otherwise) and a delete-one-item
  jackknife (items deleted from both arms together: the same test cases). For a mean, each part
  is unbiased for its source of variance plus a small share of the interaction, so the sum errs on
  the side of a wider interval;
- the interval is ``θ ± t · sqrt(V)``, with ``t`` from Student's distribution at the degrees of
  freedom of the part with the fewest among those that carry variance (``dof="min"``): ``runs - 1``
  whenever the runs differ at all, ``items - 1`` when only the items do. When the runs dominate
  this is the exact small-sample t interval. Welch-Satterthwaite's degrees of freedom
  (``dof="satterthwaite"``) give narrower intervals when the items dominate, but they grow
  exactly when the run part is underestimated: on simulated data with 3 runs they said "agrees"
  on null data 3.7 % of the time (``min``: 1.7 %), so they are an option, not the default. The
  price of ``min`` is power when the runs hardly differ and the items vary a lot.

The verdict is ``"agrees"`` when the interval lies above 0 (the first arm is better, as the claim
expects), ``"differs"`` when it lies below 0 and ``"inconclusive"`` otherwise, including with a
single run, or runs and items that do not vary at all (identical differences give no estimate of
the spread, not certainty). ``tests/test_stats.py`` checks the coverage and the
false-"agrees" rate on simulated data with run and item effects.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as _scipy_stats

from .checks import integer, number

VERDICTS = ("agrees", "differs", "inconclusive")
METHODS = ("jackknife", "bootstrap")


@dataclass(frozen=True)
class Comparison:
    """``effect``: how much the first arm is better, in the metric's units (positive when it is);
    ``low``, ``high``: its confidence interval; ``n``: runs per arm; ``items``: items per run;
    ``verdict``: agrees / differs / inconclusive; ``method`` and ``confidence`` as asked."""

    effect: float
    low: float
    high: float
    n: int | tuple[int, int]
    items: int
    verdict: str
    method: str
    confidence: float

    def as_dict(self) -> dict:
        return {"effect": self.effect, "low": self.low, "high": self.high, "n": self.n, "items": self.items,
                "verdict": self.verdict, "method": self.method, "confidence": self.confidence}

    @classmethod
    def from_dict(cls, d: dict) -> "Comparison":
        """The inverse of :meth:`as_dict` after a results file's round trip, where an unbounded
        interval's ``-inf`` / ``+inf`` were written as ``None`` (JSON has no infinities)."""
        n = d["n"] if isinstance(d["n"], int) else tuple(d["n"])
        low = -np.inf if d["low"] is None else float(d["low"])
        high = np.inf if d["high"] is None else float(d["high"])
        return cls(float(d["effect"]), low, high, n, int(d["items"]), d["verdict"], d["method"], float(d["confidence"]))

    def __str__(self) -> str:
        runs = self.n if isinstance(self.n, int) else f"{self.n[0]} and {self.n[1]}"
        return (f"{self.effect:+.3g} [{self.low:+.3g}, {self.high:+.3g}] ({100 * self.confidence:g} % interval, "
                f"{runs} runs per arm): {self.verdict}")


# --------------------------------------------------------------------------- per-run scores

def _mean_score(sums: np.ndarray, count: np.ndarray) -> np.ndarray:
    return sums[..., 0] / count


def _ratio_score(sums: np.ndarray, count: np.ndarray) -> np.ndarray:
    return sums[..., 0] / sums[..., 1]


def _f1_score(sums: np.ndarray, count: np.ndarray) -> np.ndarray:
    tp, fp, fn = sums[..., 0], sums[..., 1], sums[..., 2]
    denominator = 2 * tp + fp + fn
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denominator > 0, 2 * tp / np.where(denominator > 0, denominator, 1), 1.0)


def _as_runs_items(values, name: str, width: int) -> np.ndarray:
    """``(runs, items, width)`` float array of one arm."""
    arr = np.asarray(values, dtype=float)
    if width == 1:
        if arr.ndim not in (1, 2):
            raise ValueError(f"{name} must have shape (runs,) or (runs, items), got {arr.shape}")
        arr = arr.reshape(arr.shape[0], -1, 1) if arr.ndim == 2 else arr.reshape(-1, 1, 1)
    elif arr.ndim != 3 or arr.shape[2] != width:
        raise ValueError(f"{name} must have shape (runs, items, {width}), got {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{name} needs at least one run and one item, got shape {arr.shape[:2]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} holds a NaN or an infinite value")
    return arr


def _check_options(paired, confidence, n_boot, method, dof_rule):
    if dof_rule not in DOF_RULES:
        raise ValueError(f"dof must be one of {', '.join(DOF_RULES)}; got {dof_rule!r}")
    if not isinstance(paired, (bool, np.bool_)):
        raise ValueError(f"paired must be True or False, got {paired!r}")
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    integer("n_boot", n_boot, low=100)
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")


def _verdict(low: float, high: float) -> str:
    if low > 0:
        return "agrees"
    if high < 0:
        return "differs"
    return "inconclusive"


DOF_RULES = ("min", "satterthwaite")


def _degrees_of_freedom(parts, dofs, rule: str) -> float:
    """Degrees of freedom of the t quantile: the fewest among the parts that carry any variance
    (``min``), or Welch-Satterthwaite's (``satterthwaite``)."""
    live = [(p, d) for p, d in zip(parts, dofs) if p > 0 and d > 0]
    if rule == "min":
        return float(min(d for _, d in live))
    total = sum(p for p, _ in live)
    return total ** 2 / sum(p ** 2 / d for p, d in live)


def _jackknife_var(estimates: np.ndarray) -> float:
    k = len(estimates)
    return float((k - 1) / k * np.sum((estimates - estimates.mean()) ** 2)) if k > 1 else 0.0


def _compare(better, worse, score, width, lower_is_better, paired, confidence, n_boot, seed, method,
             dof_rule) -> Comparison:
    _check_options(paired, confidence, n_boot, method, dof_rule)
    a = _as_runs_items(better, "expected_better", width)
    b = _as_runs_items(worse, "expected_worse", width)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"both arms must be scored on the same items: {a.shape[1]} and {b.shape[1]} items")
    if paired and a.shape[0] != b.shape[0]:
        raise ValueError(f"paired arms need as many runs each (the same seeds): {a.shape[0]} and {b.shape[0]}; "
                         "pass paired=False for independent runs")
    sign = -1.0 if lower_is_better else 1.0
    items = a.shape[1]
    sums_a, sums_b = a.sum(axis=1), b.sum(axis=1)  # (runs, width)
    full = lambda sa, sb, n: sign * (score(sa, n).mean(-1) - score(sb, n).mean(-1))
    effect = float(full(sums_a, sums_b, items))
    runs = a.shape[0] if paired else (a.shape[0], b.shape[0])
    few_runs = min(a.shape[0], b.shape[0]) < 2

    if method == "jackknife":
        parts, dofs = [], []
        # delete one item from both arms: per-run sums without item i, shape (items, runs, width)
        if items > 1:
            loo_a = sums_a[None] - a.transpose(1, 0, 2)
            loo_b = sums_b[None] - b.transpose(1, 0, 2)
            parts.append(_jackknife_var(full(loo_a, loo_b, items - 1)))
            dofs.append(items - 1)
        ra, rb = score(sums_a, items), score(sums_b, items)  # per-run scores
        if few_runs:
            pass  # no spread between runs can be estimated: no interval either
        elif paired:
            diff = sign * (ra - rb)
            parts.append(_jackknife_var(np.array([np.delete(diff, r).mean() for r in range(len(diff))])))
            dofs.append(len(diff) - 1)
        else:
            for arm, s in ((ra, sign), (rb, -sign)):
                parts.append(_jackknife_var(np.array([s * np.delete(arm, r).mean() for r in range(len(arm))])))
                dofs.append(len(arm) - 1)
        variance = float(sum(parts))
        if few_runs:
            low, high = -np.inf, np.inf
        elif variance <= 0:  # no spread at all (identical differences): no basis for an interval
            low, high = -np.inf, np.inf
        else:
            dof = _degrees_of_freedom(parts, dofs, dof_rule)
            half = _scipy_stats.t.ppf(0.5 + confidence / 2, dof) * np.sqrt(variance)
            low, high = effect - half, effect + half
    else:  # the two-way percentile bootstrap: runs and items resampled with replacement
        rng = np.random.default_rng(seed)
        weights = rng.multinomial(items, np.full(items, 1 / items), size=n_boot).astype(float)  # (boot, items)
        boot_a = np.einsum("riw,bi->brw", a, weights)  # per-run sums under each item draw
        boot_b = np.einsum("riw,bi->brw", b, weights)
        pick_a = rng.integers(0, a.shape[0], size=(n_boot, a.shape[0]))
        pick_b = pick_a if paired else rng.integers(0, b.shape[0], size=(n_boot, b.shape[0]))
        sa = score(boot_a, items)[np.arange(n_boot)[:, None], pick_a].mean(1)
        sb = score(boot_b, items)[np.arange(n_boot)[:, None], pick_b].mean(1)
        draws = sign * (sa - sb)
        low, high = (float(q) for q in np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2]))
        if few_runs and items == 1:
            low, high = -np.inf, np.inf
    verdict = "inconclusive" if few_runs else _verdict(low, high)
    return Comparison(effect, float(low), float(high), runs, items, verdict, method, float(confidence))


def compare(expected_better, expected_worse, *, lower_is_better: bool = False, paired: bool = True,
            confidence: float = 0.95, n_boot: int = 10_000, seed: int = 0, method: str = "jackknife",
            dof: str = "min", weights=None) -> Comparison:
    """How much ``expected_better`` beats ``expected_worse``, with an interval and a verdict.

    Parameters
    ----------
    expected_better, expected_worse : array_like, shape ``(runs,)`` or ``(runs, items)``
        Scores of the arm the claim expects to be better, and of the other. Items (scenes, frames)
        must be the same for both arms; with ``paired``, run ``r`` of both arms shares seed ``r``.
    lower_is_better : bool
        For errors (metres, percent): the effect is then ``worse - better``.
    paired : bool
        Runs paired by seed (the run-to-run part of the variance is that of the differences).
    confidence : float
        Level of the two-sided interval; the verdict's one-sided error is half of ``1 - confidence``.
    n_boot, seed : int
        Draws and seed of ``method="bootstrap"`` (unused by the jackknife).
    method : {"jackknife", "bootstrap"}
        The calibrated two-way jackknife t interval (see the module's doc), or the two-way
        percentile bootstrap, which is too narrow at a few runs.
    dof : {"min", "satterthwaite"}
        Degrees of freedom of the jackknife's t quantile (see the module's doc).
    weights : array_like, shape ``(items,)``, optional
        Per-item weights, the same for both arms: a run's score is then the weighted mean of its
        items. An item that is a group (a frame of several vehicle pairs, given as its mean error,
        weighted by its number of pairs) is resampled as a whole, so the score is still the mean
        over the pairs while the interval allows for what the pairs of one frame share.

    Returns
    -------
    Comparison
        ``effect``, ``low``, ``high``, ``n`` (runs per arm), ``items`` and ``verdict``.
    """
    if weights is None:
        return _compare(expected_better, expected_worse, _mean_score, 1, lower_is_better, paired, confidence,
                        n_boot, seed, method, dof)
    a = _as_runs_items(expected_better, "expected_better", 1)[..., 0]
    b = _as_runs_items(expected_worse, "expected_worse", 1)[..., 0]
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or len(w) != a.shape[1] or len(w) != b.shape[1]:
        raise ValueError(f"weights must have shape (items,) = ({a.shape[1]},), got {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("weights must be finite, non-negative and not all zero")
    weighted = lambda x: np.stack([x * w, np.broadcast_to(w, x.shape)], axis=-1)
    return _compare(weighted(a), weighted(b), _ratio_score, 2, lower_is_better, paired, confidence, n_boot, seed,
                    method, dof)


def compare_f1(expected_better, expected_worse, *, paired: bool = True, confidence: float = 0.95,
               n_boot: int = 10_000, seed: int = 0, method: str = "jackknife", dof: str = "min") -> Comparison:
    """:func:`compare` for F1 from counts: each arm is ``(runs, items, 3)`` of ``tp, fp, fn`` per
    item (scene), and a run's F1 is that of its counts summed over items (the thesis's data-set F1;
    0/0 counts as 1, nothing to find and nothing claimed), never a mean of per-scene F1."""
    a, b = np.asarray(expected_better, dtype=float), np.asarray(expected_worse, dtype=float)
    if a.ndim == 4 or b.ndim == 4:  # several variants per run: the mean of their data-set F1s
        if a.ndim != 4 or b.ndim != 4 or a.shape[2:] != b.shape[2:] or a.shape[3] != 3:
            raise ValueError(f"variant arms must both have shape (runs, items, variants, 3), got {a.shape} and {b.shape}")
        k = a.shape[2]
        score = lambda sums, count: _f1_score(sums.reshape(*sums.shape[:-1], k, 3), count).mean(-1)
        return _compare(a.reshape(*a.shape[:2], 3 * k), b.reshape(*b.shape[:2], 3 * k), score, 3 * k, False, paired,
                        confidence, n_boot, seed, method, dof)
    return _compare(a, b, _f1_score, 3, False, paired, confidence, n_boot, seed, method, dof)


def f1_from_counts(counts) -> np.ndarray:
    """Per-run data-set F1 of ``(runs, items, 3)`` counts ``tp, fp, fn``: shape ``(runs,)``."""
    arr = _as_runs_items(counts, "counts", 3)
    return _f1_score(arr.sum(axis=1), arr.shape[1])


@dataclass(frozen=True)
class Estimate:
    """One arm's statistic with its confidence interval (``value``, ``low``, ``high``), over ``n``
    runs and ``items`` items, by the two-way jackknife of :func:`compare`."""

    value: float
    low: float
    high: float
    n: int
    items: int
    confidence: float

    def as_dict(self) -> dict:
        return {"value": self.value, "low": self.low, "high": self.high, "n": self.n, "items": self.items,
                "confidence": self.confidence}

    def __str__(self) -> str:
        return f"{self.value:.3g} [{self.low:.3g}, {self.high:.3g}]"


def estimate(statistic, runs: int, items: int, confidence: float = 0.95) -> Estimate:
    """The interval of a statistic of one arm (or of a difference computed inside it) that is not a
    sum over items: a ratio of counts, an AUC, a correlation of maps.

    ``statistic(run_indices, item_indices)`` returns the statistic of those runs and items (the
    mean over the runs of each run's value). Its variance is the sum of a delete-one-item and a
    delete-one-run jackknife, with Student's t at the degrees of freedom of the smaller part that
    carries variance, as :func:`compare` does; an infinite interval when neither varies.
    """
    for name, value in (("runs", runs), ("items", items)):
        integer(name, value, low=1)
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    all_runs, all_items = np.arange(runs), np.arange(items)
    value = float(statistic(all_runs, all_items))
    parts, dofs = [], []
    if items > 1:
        parts.append(_jackknife_var(np.array([statistic(all_runs, np.delete(all_items, i)) for i in range(items)])))
        dofs.append(items - 1)
    if runs > 1:
        parts.append(_jackknife_var(np.array([statistic(np.delete(all_runs, r), all_items) for r in range(runs)])))
        dofs.append(runs - 1)
    variance = float(sum(p for p in parts if np.isfinite(p)))
    if variance <= 0 or not np.isfinite(value):
        return Estimate(value, -np.inf, np.inf, int(runs), int(items), float(confidence))
    half = _scipy_stats.t.ppf(0.5 + confidence / 2, _degrees_of_freedom(parts, dofs, "min")) * np.sqrt(variance)
    return Estimate(value, value - half, value + half, int(runs), int(items), float(confidence))


def verdict_of(estimate_of_difference: Estimate) -> str:
    """agrees / differs / inconclusive for an :class:`Estimate` of a difference that a claim expects
    to be positive."""
    return _verdict(estimate_of_difference.low, estimate_of_difference.high)
