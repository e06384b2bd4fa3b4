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
  freedom of the runs whenever there are two or more runs per arm (``runs - 1`` paired, the
  smaller arm's otherwise), whether or not the run part happens to be zero: a spread that is zero
  in three runs is an estimate from three runs, not certainty, and a rule that switched to the
  items' degrees of freedom when it vanished made more evidence give a wider interval. Only with a
  single run are the items' degrees of freedom used (``items - 1``): the interval is then
  conditional on that run, which is all there is for an arm without seeds (a rule, an oracle).
  Welch-Satterthwaite's degrees of freedom (``dof="satterthwaite"``) give narrower intervals when
  the items dominate, but they said "agrees" on null data 3.7 % of the time at 3 runs (the runs'
  degrees of freedom: 1.7 %), so they are an option, not the default.

**Verdicts.** Besides the interval [L, H] of the effect (positive when the arm the claim expects to
win is better), a comparison may know ``smallest_effect`` (δ > 0: the smallest effect that would
matter, in the metric's units) and ``thesis_effect`` (Δ > 0: the thesis's own effect in the same
units). The verdict is the first of these that holds (:data:`VERDICTS`):

1. ``"negligible"``: −δ < L and H < δ, no effect of practical size either way (an equivalence test
   read off the same interval, each side erring at most half of ``1 - confidence``);
2. ``"differs"``: H < 0, the opposite direction;
3. ``"smaller"``: H < Δ and L > −δ (L > 0 without δ): the thesis's effect is excluded from above and
   no practical effect the other way is left;
4. ``"agrees"``: L > 0 and, with Δ, H ≥ Δ;
5. ``"inconclusive"``: anything else, including an unbounded interval.

A family of m secondary comparisons (noise levels, values of c, policies) takes its intervals at
:func:`family_confidence` ``(m)`` = 1 − 0.05 / m (Bonferroni), so that its verdicts hold family-wise.
0/1 outcomes (success of an episode) go through :func:`compare_successes`, whose single-run test is
the exact sign test. ``tests/test_stats.py`` checks the coverage and the false-"agrees" rate on
simulated data with run and item effects, at 3, 5 and 10 runs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import stats as _scipy_stats

from .arguments import integer, number

VERDICTS = ("agrees", "smaller", "negligible", "differs", "inconclusive")
EXPLORATORY = "exploratory"  # a label for single-run descriptive rows, outside VERDICTS
METHODS = ("jackknife", "bootstrap")
DOF_RULES = ("runs", "satterthwaite")


def _effect_size(name: str, value) -> float | None:
    return number(name, value, low=0, open_low=True, optional=True)


def verdict(low: float, high: float, smallest_effect: float | None = None, thesis_effect: float | None = None) -> str:
    """One of :data:`VERDICTS` for the interval ``[low, high]`` of an effect that a claim expects to
    be positive, given δ (``smallest_effect``) and Δ (``thesis_effect``), either of which may be
    ``None``: the rules of the module's doc, in their order."""
    delta = _effect_size("smallest_effect", smallest_effect)
    thesis = _effect_size("thesis_effect", thesis_effect)
    if not (np.isfinite(low) and np.isfinite(high)):
        return "inconclusive"
    if delta is not None and -delta < low and high < delta:
        return "negligible"
    if high < 0:
        return "differs"
    if thesis is not None and high < thesis and (low > -delta if delta is not None else low > 0):
        return "smaller"
    if low > 0 and (thesis is None or high >= thesis):
        return "agrees"
    return "inconclusive"


def family_confidence(m: int, level: float = 0.95) -> float:
    """The confidence of each of ``m`` comparisons of one family so that their verdicts hold
    family-wise at ``level`` (Bonferroni): ``1 - (1 - level) / m``."""
    integer("m", m, low=1)
    number("level", level, low=0, high=1, open_low=True, open_high=True)
    return 1 - (1 - level) / m


@dataclass(frozen=True)
class Comparison:
    """``effect``: how much the first arm is better, in the metric's units (positive when it is);
    ``low``, ``high``: its confidence interval; ``n``: runs per arm; ``items``: items per run;
    ``verdict``: one of :data:`VERDICTS` (or ``"exploratory"``, set by a caller for a descriptive
    row); ``method`` and ``confidence`` as asked; ``smallest_effect`` (δ) and ``thesis_effect`` (Δ)
    as the verdict used them (``None`` when not given); ``dof``: the t quantile's degrees of freedom
    (``None`` for an unbounded interval or an exact test); ``run_variance`` and ``item_variance``:
    the jackknife's two parts of the effect's variance (the runs', the items'), which
    :func:`power` projects to other numbers of runs and items (``None`` where not computed)."""

    effect: float
    low: float
    high: float
    n: int | tuple[int, int]
    items: int
    verdict: str
    method: str
    confidence: float
    smallest_effect: float | None = None
    thesis_effect: float | None = None
    dof: float | None = None
    run_variance: float | None = None
    item_variance: float | None = None

    def as_dict(self) -> dict:
        return {"effect": self.effect, "low": self.low, "high": self.high, "n": self.n, "items": self.items,
                "verdict": self.verdict, "method": self.method, "confidence": self.confidence,
                "smallest_effect": self.smallest_effect, "thesis_effect": self.thesis_effect, "dof": self.dof,
                "run_variance": self.run_variance, "item_variance": self.item_variance}

    @classmethod
    def from_dict(cls, d: dict) -> "Comparison":
        """The inverse of :meth:`as_dict` after a results file's round trip, where an unbounded
        interval's ``-inf`` / ``+inf`` were written as ``None`` (JSON has no infinities); a file
        written before δ, Δ and the degrees of freedom were recorded reads them as ``None``."""
        n = d["n"] if isinstance(d["n"], int) else tuple(d["n"])
        low = -np.inf if d["low"] is None else float(d["low"])
        high = np.inf if d["high"] is None else float(d["high"])
        optional = lambda key: None if d.get(key) is None else float(d[key])
        return cls(float(d["effect"]), low, high, n, int(d["items"]), d["verdict"], d["method"], float(d["confidence"]),
                   optional("smallest_effect"), optional("thesis_effect"), optional("dof"), optional("run_variance"),
                   optional("item_variance"))

    def judged(self, smallest_effect: float | None, thesis_effect: float | None) -> "Comparison":
        """The same interval judged with these δ and Δ (an exploratory row stays exploratory)."""
        kept = self.verdict if self.verdict == EXPLORATORY else verdict(self.low, self.high, smallest_effect,
                                                                        thesis_effect)
        return replace(self, verdict=kept, smallest_effect=smallest_effect, thesis_effect=thesis_effect)

    def __str__(self) -> str:
        runs = self.n if isinstance(self.n, int) else f"{self.n[0]} and {self.n[1]}"
        return (f"{self.effect:+.3g} [{self.low:+.3g}, {self.high:+.3g}] ({100 * self.confidence:g} % interval, "
                f"{runs} runs per arm): {self.verdict}")


def run_spread_bounds(comparison: Comparison, coverage: float = 0.8) -> tuple[float, float] | None:
    """Factors ``(low, high)`` by which the true run variance may differ from the one estimated from
    the comparison's runs, at ``coverage`` (the chi-square interval with ``runs - 1`` degrees of
    freedom: at 5 runs and 80 %, about 0.5 to 3.7). ``None`` with fewer than two runs."""
    number("coverage", coverage, low=0, high=1, open_low=True, open_high=True)
    n = comparison.n if isinstance(comparison.n, int) else min(comparison.n)
    if n < 2:
        return None
    tail = (1 - coverage) / 2
    return float((n - 1) / _scipy_stats.chi2.ppf(1 - tail, n - 1)), float((n - 1) / _scipy_stats.chi2.ppf(tail, n - 1))


def runs_to_decide(comparison: Comparison, smallest_effect: float | None = None,
                   items: int | None = None) -> int | None:
    """Runs per arm at which the interval's half-width would fall below δ / 2 (δ: ``smallest_effect``,
    else the comparison's own), the width at which every outcome gets a verdict other than
    inconclusive (an effect within δ / 2 of 0 is then negligible, one beyond it excludes 0), if the
    spread seen here held: the run part of the variance shrinks as 1 / runs, the item part as
    1 / items (``items``: the comparison's unless given), so the items can keep the half-width above
    δ / 2 however many runs there are (then 10 000, the most this returns). ``None`` when it cannot
    be said (one run, an unbounded interval, no δ)."""
    delta = _effect_size("smallest_effect", smallest_effect if smallest_effect is not None
                         else comparison.smallest_effect)
    if delta is None or _projected_sd(comparison, 2, items) is None:
        return None
    quantile = lambda runs: _scipy_stats.t.ppf(0.5 + comparison.confidence / 2, runs - 1)
    for runs in range(2, 10_001):
        if quantile(runs) * _projected_sd(comparison, runs, items) < delta / 2:
            return runs
    return 10_000


def _projected_sd(comparison: Comparison, runs: int, items: int | None, run_scale: float = 1.0):
    """The effect's standard error at ``runs`` runs per arm and ``items`` items (default: the
    comparison's): each jackknife part scaled by the runs or the items it is estimated from (the
    whole variance as if of the runs, when the parts were not recorded), the run part also by
    ``run_scale``. ``None`` when it cannot be said (one run, an unbounded interval)."""
    n = comparison.n if isinstance(comparison.n, int) else min(comparison.n)
    if n < 2 or not (np.isfinite(comparison.low) and np.isfinite(comparison.high)):
        return None
    items = comparison.items if items is None else items
    if comparison.run_variance is not None and comparison.item_variance is not None:
        variance = run_scale * comparison.run_variance * n / runs + comparison.item_variance * comparison.items / items
    else:
        half = (comparison.high - comparison.low) / 2
        variance = run_scale * (half / _scipy_stats.t.ppf(0.5 + comparison.confidence / 2, n - 1)) ** 2 * n / runs
    return float(np.sqrt(max(variance, 0.0)))


def power(comparison: Comparison, runs: int, effect: float | None = None, items: int | None = None,
          run_scale: float = 1.0) -> float | None:
    """The chance that the same comparison at ``runs`` runs per arm and ``items`` test items (default:
    the comparison's) finds its interval above 0 if the true effect were ``effect`` (δ, the
    comparison's smallest effect that matters, unless given) and the spread were what it was here:
    Student's noncentral t with ``runs - 1`` degrees of freedom, noncentrality ``effect / se`` with
    the standard error projected from the comparison's run and item parts (each scaled by its own
    count), at the comparison's confidence. ``run_scale`` multiplies the run part, for the power at a
    bound of the run spread (:func:`run_spread_bounds`). ``None`` when it cannot be said (one run, an
    unbounded interval, no effect)."""
    integer("runs", runs, low=2, high=100_000)
    integer("items", items, low=1, optional=True)
    number("run_scale", run_scale, low=0, open_low=True)
    effect = _effect_size("effect", effect if effect is not None else comparison.smallest_effect)
    se = _projected_sd(comparison, runs, items, run_scale)
    if effect is None or se is None:
        return None
    if se == 0:
        return 1.0
    quantile = _scipy_stats.t.ppf(0.5 + comparison.confidence / 2, runs - 1)
    return float(_scipy_stats.nct.sf(quantile, runs - 1, effect / se))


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


SINGLE_RUN = (EXPLORATORY, "judged")


def _check_single_run(single_run):
    if single_run not in SINGLE_RUN:
        raise ValueError(f"single_run must be one of {', '.join(SINGLE_RUN)}; got {single_run!r}")


def _degrees_of_freedom(parts, dofs, runs_dof: int | None, rule: str) -> float | None:
    """Degrees of freedom of the t quantile: those of the runs when there are two or more
    (``runs_dof``), else those of the items (``rule="runs"``); or Welch-Satterthwaite's over the
    parts that carry variance (``rule="satterthwaite"``). ``None``: no degrees of freedom at all."""
    if rule == "runs":
        return float(runs_dof) if runs_dof is not None else (float(max(dofs)) if dofs else None)
    live = [(p, d) for p, d in zip(parts, dofs) if p > 0 and d > 0]
    if not live:
        return None
    total = sum(p for p, _ in live)
    return total ** 2 / sum(p ** 2 / d for p, d in live)


def _jackknife_var(estimates: np.ndarray) -> float:
    k = len(estimates)
    return float((k - 1) / k * np.sum((estimates - estimates.mean()) ** 2)) if k > 1 else 0.0


def _compare(better, worse, score, width, lower_is_better, paired, confidence, n_boot, seed, method,
             dof_rule, smallest_effect, thesis_effect, single_run) -> Comparison:
    _check_options(paired, confidence, n_boot, method, dof_rule)
    _check_single_run(single_run)
    delta = _effect_size("smallest_effect", smallest_effect)
    thesis = _effect_size("thesis_effect", thesis_effect)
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
    fewest = min(a.shape[0], b.shape[0])
    # one run of one arm against several of the other, unpaired: that arm's run spread is unknown
    unknown_spread = fewest < 2 and max(a.shape[0], b.shape[0]) > 1
    dof = run_part = item_part = None

    if method == "jackknife":
        parts, dofs = [], []
        # delete one item from both arms: per-run sums without item i, shape (items, runs, width)
        if items > 1:
            loo_a = sums_a[None] - a.transpose(1, 0, 2)
            loo_b = sums_b[None] - b.transpose(1, 0, 2)
            parts.append(_jackknife_var(full(loo_a, loo_b, items - 1)))
            dofs.append(items - 1)
        item_part = parts[0] if parts else 0.0
        ra, rb = score(sums_a, items), score(sums_b, items)  # per-run scores
        runs_dof = None
        if fewest >= 2 and paired:
            diff = sign * (ra - rb)
            parts.append(_jackknife_var(np.array([np.delete(diff, r).mean() for r in range(len(diff))])))
            dofs.append(len(diff) - 1)
            runs_dof = len(diff) - 1
        elif fewest >= 2:
            for arm, s in ((ra, sign), (rb, -sign)):
                parts.append(_jackknife_var(np.array([s * np.delete(arm, r).mean() for r in range(len(arm))])))
                dofs.append(len(arm) - 1)
            runs_dof = fewest - 1
        variance = float(sum(parts))
        run_part = None if unknown_spread else float(variance - item_part)
        dof = None if unknown_spread else _degrees_of_freedom(parts, dofs, runs_dof, dof_rule)
        if dof is None or variance <= 0:  # no spread at all (identical differences): no basis for an interval
            low, high, dof = -np.inf, np.inf, None
        else:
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
        if unknown_spread or (fewest < 2 and items == 1):
            low, high = -np.inf, np.inf
    said = verdict(low, high, delta, thesis)
    if max(a.shape[0], b.shape[0]) == 1 and single_run == EXPLORATORY:
        said = EXPLORATORY
    return Comparison(effect, float(low), float(high), runs, items, said, method, float(confidence), delta, thesis, dof,
                      run_part, None if run_part is None else float(item_part))


def compare(expected_better, expected_worse, *, lower_is_better: bool = False, paired: bool = True,
            confidence: float = 0.95, n_boot: int = 10_000, seed: int = 0, method: str = "jackknife",
            dof: str = "runs", weights=None, smallest_effect: float | None = None,
            thesis_effect: float | None = None, single_run: str = EXPLORATORY) -> Comparison:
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
        Level of the two-sided interval; the verdict's one-sided error is half of ``1 - confidence``
        (a family of m comparisons: :func:`family_confidence`).
    n_boot, seed : int
        Draws and seed of ``method="bootstrap"`` (unused by the jackknife).
    method : {"jackknife", "bootstrap"}
        The calibrated two-way jackknife t interval (see the module's doc), or the two-way
        percentile bootstrap, which is too narrow at a few runs.
    dof : {"runs", "satterthwaite"}
        Degrees of freedom of the jackknife's t quantile (see the module's doc).
    weights : array_like, shape ``(items,)``, optional
        Per-item weights, the same for both arms: a run's score is then the weighted mean of its
        items. An item that is a group (a frame of several vehicle pairs, given as its mean error,
        weighted by its number of pairs) is resampled as a whole, so the score is still the mean
        over the pairs while the interval allows for what the pairs of one frame share.
    smallest_effect, thesis_effect : float, optional
        δ and Δ of the verdict (module's doc), positive, in the metric's units; for
        ``lower_is_better``, Δ is the thesis's reduction.
    single_run : {"exploratory", "judged"}
        With one run per arm the interval is over the items, conditional on that run. For a trained
        model (one seed) that is no verdict: ``"exploratory"`` (the default) labels it so; an arm
        without seeds (a rule, an oracle, a closed-form estimator) is ``"judged"``.

    Returns
    -------
    Comparison
        ``effect``, ``low``, ``high``, ``n`` (runs per arm), ``items`` and ``verdict``.
    """
    options = dict(confidence=confidence, n_boot=n_boot, seed=seed, method=method, dof_rule=dof,
                   smallest_effect=smallest_effect, thesis_effect=thesis_effect, single_run=single_run)
    if weights is None:
        return _compare(expected_better, expected_worse, _mean_score, 1, lower_is_better, paired, **options)
    a = _as_runs_items(expected_better, "expected_better", 1)[..., 0]
    b = _as_runs_items(expected_worse, "expected_worse", 1)[..., 0]
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or len(w) != a.shape[1] or len(w) != b.shape[1]:
        raise ValueError(f"weights must have shape (items,) = ({a.shape[1]},), got {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("weights must be finite, non-negative and not all zero")
    weighted = lambda x: np.stack([x * w, np.broadcast_to(w, x.shape)], axis=-1)
    return _compare(weighted(a), weighted(b), _ratio_score, 2, lower_is_better, paired, **options)


def compare_f1(expected_better, expected_worse, *, paired: bool = True, confidence: float = 0.95,
               n_boot: int = 10_000, seed: int = 0, method: str = "jackknife", dof: str = "runs",
               smallest_effect: float | None = None, thesis_effect: float | None = None,
               single_run: str = EXPLORATORY) -> Comparison:
    """:func:`compare` for F1 from counts: each arm is ``(runs, items, 3)`` of ``tp, fp, fn`` per
    item (scene), and a run's F1 is that of its counts summed over items (the thesis's data-set F1;
    0/0 counts as 1, nothing to find and nothing claimed), never a mean of per-scene F1."""
    options = dict(confidence=confidence, n_boot=n_boot, seed=seed, method=method, dof_rule=dof,
                   smallest_effect=smallest_effect, thesis_effect=thesis_effect, single_run=single_run)
    a, b = np.asarray(expected_better, dtype=float), np.asarray(expected_worse, dtype=float)
    if a.ndim == 4 or b.ndim == 4:  # several variants per run: the mean of their data-set F1s
        if a.ndim != 4 or b.ndim != 4 or a.shape[2:] != b.shape[2:] or a.shape[3] != 3:
            raise ValueError(f"variant arms must both have shape (runs, items, variants, 3), got {a.shape} and {b.shape}")
        k = a.shape[2]
        score = lambda sums, count: _f1_score(sums.reshape(*sums.shape[:-1], k, 3), count).mean(-1)
        return _compare(a.reshape(*a.shape[:2], 3 * k), b.reshape(*b.shape[:2], 3 * k), score, 3 * k, False, paired,
                        **options)
    return _compare(a, b, _f1_score, 3, False, paired, **options)


def _outcomes(values, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise ValueError(f"{name} must have shape (runs, items) of 0/1 outcomes, got {arr.shape}")
    if not np.all((arr == 0) | (arr == 1)):
        raise ValueError(f"{name} must hold 0/1 outcomes (failure / success) only")
    return arr


def _cluster_sums(x: np.ndarray, clusters) -> tuple[np.ndarray, np.ndarray]:
    """Per-cluster sums of ``x`` (``(..., items)``) and the clusters' sizes, clusters in order of first
    appearance."""
    labels = np.asarray(clusters)
    if labels.ndim != 1 or len(labels) != x.shape[-1]:
        raise ValueError(f"clusters must have shape (items,) = ({x.shape[-1]},), got {labels.shape}")
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))  # relabel clusters by first appearance
    groups = order[inverse]
    sums = np.zeros(x.shape[:-1] + (groups.max() + 1,))
    np.add.at(sums, (..., groups), x)
    return sums, np.bincount(groups).astype(float)


def compare_successes(expected_better, expected_worse, *, paired: bool = True, clusters=None,
                      smallest_effect: float | None = None, thesis_effect: float | None = None,
                      confidence: float = 0.95, single_run: str = EXPLORATORY) -> Comparison:
    """The difference of two arms' success rates, from 0/1 outcomes of shape ``(runs, items)``
    (episodes, the same for both arms), with an interval and a verdict.

    ``clusters`` (shape ``(items,)``) groups items that are not independent (several targets of one
    scene): they are resampled, or counted, as a whole.

    - **One run** (an arm without seeds, or one trained model): the items' differences decide, by
      the exact sign test on the discordant items (with ``clusters``, on the clusters whose summed
      difference is not zero). Without clusters the interval is exact and conservative: the
      Clopper-Pearson intervals of the discordant share ``m`` of the items and of the share ``q``
      of the discordant items that favour the first arm, each side of each given half of its
      error (Bonferroni), combined into the rate difference ``m · (2q - 1)``; it excludes 0 exactly
      when the one-sided sign test rejects at ``(1 - confidence) / 4``. So 12 of 12 discordant
      pairs agree, 4 of 4 do not (one-sided p = 1/16), and false "agrees" on null data stays below
      1.25 %. With clusters the interval is the clusters' jackknife (approximate; where every
      cluster is alike, the conditional Clopper-Pearson interval of the clusters' signs), widened
      to hold 0 on any side where the exact one-sided sign test on the clusters does not reject at
      the same level ``(1 - confidence) / 4``, so that clusters of one item give the same verdict
      as no clusters. As in :func:`compare`, ``single_run="judged"`` gives the verdict
      for arms without seeds; a single trained model stays ``"exploratory"`` (the default).
    - **Several runs**: :func:`compare`'s jackknife on the rates at ``runs - 1`` degrees of freedom,
      each cluster an item weighted by its size (resampled whole).
    """
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    _check_single_run(single_run)
    delta = _effect_size("smallest_effect", smallest_effect)
    thesis = _effect_size("thesis_effect", thesis_effect)
    a, b = _outcomes(expected_better, "expected_better"), _outcomes(expected_worse, "expected_worse")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"both arms must be scored on the same items: {a.shape[1]} and {b.shape[1]} items")
    labels = np.arange(a.shape[1]) if clusters is None else clusters
    if a.shape[0] > 1 or b.shape[0] > 1:
        sums_a, sizes = _cluster_sums(a, labels)
        sums_b, _ = _cluster_sums(b, labels)
        return compare(sums_a / sizes, sums_b / sizes, paired=paired, confidence=confidence, weights=sizes,
                       smallest_effect=delta, thesis_effect=thesis)
    diff, _ = _cluster_sums(a[0] - b[0], labels)
    items = a.shape[1]
    effect = float(diff.sum() / items)
    favour, against = int(np.sum(diff > 0)), int(np.sum(diff < 0))
    discordant = favour + against
    tail = (1 - confidence) / 4  # half of each side's error to q, half to the discordant share
    if discordant == 0:  # no item tells the arms apart: nothing to test, no interval
        low, high = -np.inf, np.inf
    elif clusters is None:
        q_low, q_high = _clopper_pearson(favour, discordant, tail)
        m_low, m_high = _clopper_pearson(discordant, items, tail)
        low = (2 * q_low - 1) * (m_high if q_low < 0.5 else m_low)
        high = (2 * q_high - 1) * (m_high if q_high > 0.5 else m_low)
    else:  # the clusters' jackknife interval, which holds 0 on a side where the exact sign test does not reject
        sums_a, sizes = _cluster_sums(a, labels)
        sums_b, _ = _cluster_sums(b, labels)
        rough = compare(sums_a / sizes, sums_b / sizes, confidence=confidence, weights=sizes, single_run="judged")
        low, high = rough.low, rough.high
        if not (np.isfinite(low) and np.isfinite(high)):  # every cluster alike: no spread for the jackknife
            q_low, q_high = _clopper_pearson(favour, discordant, 2 * tail)
            share = float(np.abs(diff).sum() / items)  # conditional on the discordant clusters and their sizes
            low, high = share * (2 * q_low - 1), share * (2 * q_high - 1)
        if sign_test_p(favour, against) > tail:  # the same one-sided level as without clusters
            low = min(low, 0.0)
        if sign_test_p(against, favour) > tail:
            high = max(high, 0.0)
    said = EXPLORATORY if single_run == EXPLORATORY else verdict(low, high, delta, thesis)
    method = "exact sign test" if clusters is None else "exact sign test on clusters, jackknife interval"
    return Comparison(effect, float(low), float(high), 1, items, said, method, float(confidence), delta, thesis, None)


def _clopper_pearson(successes: int, trials: int, tail: float) -> tuple[float, float]:
    """The exact binomial interval of a share, each side erring at most ``tail``."""
    low = 0.0 if successes == 0 else float(_scipy_stats.beta.ppf(tail, successes, trials - successes + 1))
    high = 1.0 if successes == trials else float(_scipy_stats.beta.ppf(1 - tail, successes + 1, trials - successes))
    return low, high


def sign_test_p(favour: int, against: int) -> float:
    """One-sided p-value of the exact sign test: the chance of ``favour`` or more of
    ``favour + against`` discordant pairs favouring the first arm when either is as likely."""
    integer("favour", favour, low=0)
    integer("against", against, low=0)
    n = favour + against
    return 1.0 if n == 0 else float(_scipy_stats.binom.sf(favour - 1, n, 0.5))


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
    delete-one-run jackknife, with Student's t at the runs' degrees of freedom (the items' with a
    single run), as :func:`compare` does. The interval is unbounded when neither part varies, and
    when the statistic is undefined (not finite) on the full sample or in any leave-one-out: an
    AUC whose positives all lie in one sequence is no more certain for it.
    """
    for name, value in (("runs", runs), ("items", items)):
        integer(name, value, low=1)
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    all_runs, all_items = np.arange(runs), np.arange(items)
    value = float(statistic(all_runs, all_items))
    unbounded = Estimate(value, -np.inf, np.inf, int(runs), int(items), float(confidence))
    parts = []
    leave_outs = []
    if items > 1:
        leave_outs.append(np.array([statistic(all_runs, np.delete(all_items, i)) for i in range(items)], dtype=float))
    if runs > 1:
        leave_outs.append(np.array([statistic(np.delete(all_runs, r), all_items) for r in range(runs)], dtype=float))
    if not np.isfinite(value) or any(not np.all(np.isfinite(x)) for x in leave_outs):
        return unbounded
    parts = [_jackknife_var(x) for x in leave_outs]
    variance = float(sum(parts))
    dof = runs - 1 if runs > 1 else items - 1
    if variance <= 0 or dof < 1:
        return unbounded
    half = _scipy_stats.t.ppf(0.5 + confidence / 2, dof) * np.sqrt(variance)
    return Estimate(value, value - half, value + half, int(runs), int(items), float(confidence))


def verdict_of(estimate_of_difference: Estimate, smallest_effect: float | None = None,
               thesis_effect: float | None = None) -> str:
    """One of :data:`VERDICTS` for an :class:`Estimate` of a difference that a claim expects to be
    positive."""
    return verdict(estimate_of_difference.low, estimate_of_difference.high, smallest_effect, thesis_effect)
