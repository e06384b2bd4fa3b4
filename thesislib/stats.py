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
  is unbiased for its source of variance plus a share of the run × item interaction, so the sum
  counts the interaction twice and errs on the side of a wider interval;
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

**Three parts of the variance, for sizing.** Write the paired difference of run ``r`` on item ``i``
as ``d_ri = θ + a_r + b_i + e_ri``: a run effect (variance σ²_run), an item effect (σ²_item) and a
run × item residual (σ²_e). The effect's variance at R runs and I items is then
``V = σ²_run/R + σ²_item/I + σ²_e/(R·I)``: more runs shrink the residual's part too, not only the
run part. Every jackknife comparison records the three parts at its own design, ``run_variance``
(σ²_run/R), ``item_variance`` (σ²_item/I) and ``interaction_variance`` (σ²_e/(R·I)), from three
jackknifes of the effect θ(runs, items) (deleting a run deletes it from both arms when paired):

- ``J_R``, the delete-one-run jackknife, and ``J_I``, the delete-one-item one, those of the interval;
- ``J_RI = (R−1)(I−1)/(R·I) · Σ_ri (θ₋ᵣ₋ᵢ − θ₋ᵣ· − θ·₋ᵢ + θ··)²``, of the delete-both values
  ``θ₋ᵣ₋ᵢ`` (run r and item i left out) double-centred over runs and items (the dots: their means).

For a mean of ``d_ri`` these are exactly the classical two-way random-effects ANOVA's mean squares
divided by R·I: ``J_R = MS_run/(R·I)``, ``E[MS_run] = σ²_e + I·σ²_run``; ``J_I = MS_item/(R·I)``,
``E[MS_item] = σ²_e + R·σ²_item``; ``J_RI = MS_e/(R·I)``, ``E[MS_e] = σ²_e``. So
``E[J_R] = σ²_run/R + σ²_e/(RI)``, ``E[J_I] = σ²_item/I + σ²_e/(RI)``, ``E[J_RI] = σ²_e/(RI)``, and the
parts are ``J_R − J_RI``, ``J_I − J_RI`` and ``J_RI``, unbiased. For a smooth statistic that is not a
mean (the F1 of summed counts, a weighted mean, the pooled AP of
:func:`thesislib.traffic.close_calls.anticipation.compare_pooled` through :func:`estimate`) the same
expectations hold to first order, the statistic being then the mean of its influence values. A part
estimated negative (its mean square below the residual's: no sign of that source) is set to 0 and
its mean square pooled into the residual's, weighted by degrees of freedom (``R − 1``, ``I − 1``,
``(R − 1)(I − 1)``), the classical remedy; otherwise the parts add up to the interval's variance as
``J_R + J_I = run + item + 2 · interaction``. One item: the residual cannot be told from the run
effect and is in the run part (interaction 0); one run: likewise in the item part.

:func:`power`, :func:`runs_to_decide` and :func:`power_at_delta` project the parts to R′ runs and I′
items: the interval's variance as ``run·R/R′ + item·I/I′ + 2·interaction·R·I/(R′·I′)`` (the jackknife's
half-width, which decides a verdict) and the effect's own as the same with the interaction once. With
R′ → ∞ the half-width tends to ``z · sqrt(item·I/I′)``; where that is at least δ/2, no number of
runs decides (:data:`NEVER`), only more items would. A comparison read from a file written before
the interaction was recorded projects its two one-way parts as then (run part by runs, item part by
items); one without parts (older still, or made by hand) projects its whole variance as the runs'.

**Seeds that misbehave.** :func:`failed_runs` is the one rule of a failed run (a non-finite score, or
one worse than a trivial predictor's on validation), for notebooks to flag, never to drop silently;
:func:`per_run_differences` gives each seed's paired difference, as :func:`compare` and
:func:`compare_f1` score a run; :func:`sign_flip_p` is the exact sign-flip (permutation) test of their
mean over the 2^n sign assignments, distribution-free but unable to go below ``2^-n`` (1/32 at 5
seeds: no distribution-free test reaches 2.5 % there), and :func:`seeds_agree` says, from
:data:`SEED_TEST_MIN_RUNS` paired seeds on, whether it and the interval agree on excluding 0. Every
paired comparison of :func:`compare`, :func:`compare_f1` and :func:`compare_successes` carries its
seeds' differences (``Comparison.run_differences``, one per seed, even with one) and its failed runs
(``Comparison.failed_runs``: a compared score that is not finite is refused, naming its run; the
optional hook ``validation=(better, worse)``, with ``trivial``, flags runs whose validation score is
not finite or worse than the trivial predictor's, and keeps them); :func:`estimate` with
``run_mean`` records each run's value (``Estimate.run_values``) for a comparison built from it.
"""

from __future__ import annotations

import math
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
    (``None`` for an unbounded interval or an exact test); ``run_variance``, ``item_variance`` and
    ``interaction_variance``: the three parts of the effect's variance at this design, σ²_run/R,
    σ²_item/I and σ²_e/(R·I) (the module's doc), which :func:`power` and :func:`runs_to_decide`
    project to other numbers of runs and items (``None`` where not computed). A file written before
    ``interaction_variance`` was recorded reads it as ``None``; its ``run_variance`` and
    ``item_variance`` are then the two one-way jackknifes (each holding a share of the interaction),
    projected as they were then.

    ``run_differences``: one number per paired seed, that run's difference of the two arms' scores
    over all items (:func:`per_run_differences`; their mean is ``effect``), for the page's strip of
    seeds and the sign-flip test over them (:func:`sign_flip_p`, :func:`seeds_agree`); ``None`` for
    unpaired runs and in a file written before they were recorded. ``failed_runs``: the runs that
    failed by the one rule of :func:`failed_runs`, each ``(arm, run, reason)`` with ``arm``
    ``"expected_better"`` or ``"expected_worse"``; ``()`` when none did, ``None`` in a file written
    before they were recorded. A failed run stays in the comparison, flagged, never dropped.
    ``gated``: why the comparison is not tested (a gate declared before it failed: notebook 07 tests
    a view's generalisation gap only where the view beats the rays-only control); its interval is
    kept and shown, and its verdict, however judged, is ``inconclusive``. ``None``: not gated."""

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
    interaction_variance: float | None = None
    run_differences: tuple[float, ...] | None = None
    failed_runs: tuple[tuple[str, int, str], ...] | None = None
    gated: str | None = None

    def __post_init__(self):
        if self.run_differences is not None:
            object.__setattr__(self, "run_differences", tuple(float(d) for d in self.run_differences))
        if self.failed_runs is not None:
            object.__setattr__(self, "failed_runs", tuple((str(a), int(r), str(why)) for a, r, why in self.failed_runs))

    def as_dict(self) -> dict:
        return {"effect": self.effect, "low": self.low, "high": self.high, "n": self.n, "items": self.items,
                "verdict": self.verdict, "method": self.method, "confidence": self.confidence,
                "smallest_effect": self.smallest_effect, "thesis_effect": self.thesis_effect, "dof": self.dof,
                "run_variance": self.run_variance, "item_variance": self.item_variance,
                "interaction_variance": self.interaction_variance,
                "run_differences": None if self.run_differences is None else list(self.run_differences),
                "failed_runs": None if self.failed_runs is None else
                [{"arm": a, "run": r, "reason": why} for a, r, why in self.failed_runs], "gated": self.gated}

    @classmethod
    def from_dict(cls, d: dict) -> "Comparison":
        """The inverse of :meth:`as_dict` after a results file's round trip, where an unbounded
        interval's ``-inf`` / ``+inf`` were written as ``None`` (JSON has no infinities); a file
        written before δ, Δ, the degrees of freedom, the variance parts, the per-seed differences or
        the failed runs were recorded reads them as ``None``; a non-finite effect (written as ``None``)
        reads as ``nan``."""
        n = d["n"] if isinstance(d["n"], int) else tuple(d["n"])
        low = -np.inf if d["low"] is None else float(d["low"])
        high = np.inf if d["high"] is None else float(d["high"])
        optional = lambda key: None if d.get(key) is None else float(d[key])
        # a non-finite effect or difference (a log ratio with one score 0) was written as None too: nan
        differences = None if d.get("run_differences") is None else tuple(np.nan if x is None else float(x)
                                                                          for x in d["run_differences"])
        failed = None if d.get("failed_runs") is None else tuple((f["arm"], int(f["run"]), f["reason"])
                                                                 for f in d["failed_runs"])
        effect = np.nan if d["effect"] is None else float(d["effect"])
        return cls(effect, low, high, n, int(d["items"]), d["verdict"], d["method"], float(d["confidence"]),
                   optional("smallest_effect"), optional("thesis_effect"), optional("dof"), optional("run_variance"),
                   optional("item_variance"), optional("interaction_variance"), differences, failed, d.get("gated"))

    def judged(self, smallest_effect: float | None, thesis_effect: float | None) -> "Comparison":
        """The same interval judged with these δ and Δ (an exploratory row stays exploratory, a gated
        one inconclusive)."""
        kept = self.verdict if self.verdict == EXPLORATORY else "inconclusive" if self.gated else verdict(
            self.low, self.high, smallest_effect, thesis_effect)
        return replace(self, verdict=kept, smallest_effect=smallest_effect, thesis_effect=thesis_effect)

    def gate(self, passed: bool, reason: str) -> "Comparison":
        """This comparison, gated with ``reason`` (verdict ``inconclusive``) unless ``passed``."""
        return self if passed else replace(self, verdict="inconclusive" if self.verdict != EXPLORATORY
                                           else self.verdict, gated=reason)

    def __str__(self) -> str:
        runs = self.n if isinstance(self.n, int) else f"{self.n[0]} and {self.n[1]}"
        return (f"{self.effect:+.3g} [{self.low:+.3g}, {self.high:+.3g}] ({100 * self.confidence:g} % interval, "
                f"{runs} runs per arm): {self.verdict}" + (f" (not tested: {self.gated})" if self.gated else ""))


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


NEVER = math.inf
"""What :func:`runs_to_decide` returns when no number of runs decides: the items' part of the variance
alone keeps the half-width at or above δ/2 at the given items (only more items would decide). It is
``math.inf``, so that ``runs <= n`` and ``runs >= 10_000`` read naturally; a results file stores it as
``None`` (JSON has no infinities)."""


def _fewest(comparison: Comparison) -> int:
    return comparison.n if isinstance(comparison.n, int) else min(comparison.n)


def runs_to_decide(comparison: Comparison, smallest_effect: float | None = None,
                   items: int | None = None) -> int | float | None:
    """Runs per arm at which the interval's half-width would fall below δ / 2 (δ: ``smallest_effect``,
    else the comparison's own), the width at which every outcome gets a verdict other than
    inconclusive (an effect within δ / 2 of 0 is then negligible, one beyond it excludes 0), if the
    spread seen here held: the interval's variance projected from the comparison's three parts (the
    module's doc: the run part shrinks as 1 / runs, the item part as 1 / items, the run × item part
    as 1 / (runs · items); ``items``: the comparison's unless given). :data:`NEVER` (``math.inf``)
    exactly when the item part alone keeps the half-width at or above δ / 2 however many runs there
    are (its limit ``z · sqrt(item part)``); else the smallest such number of runs, however large.
    A comparison without recorded parts projects its whole variance as the runs' (never
    :data:`NEVER`). ``None`` when it cannot be said (one run, an unbounded interval, no δ)."""
    integer("items", items, low=1, optional=True)
    delta = _effect_size("smallest_effect", smallest_effect if smallest_effect is not None
                         else comparison.smallest_effect)
    if delta is None or _projected_variances(comparison, 2, items) is None:
        return None
    level = 0.5 + comparison.confidence / 2
    target = delta / 2
    if _scipy_stats.norm.ppf(level) * np.sqrt(_item_floor(comparison, items)) >= target:
        return NEVER
    half = lambda runs: _scipy_stats.t.ppf(level, runs - 1) * np.sqrt(_projected_variances(comparison, runs, items)[0])
    if half(2) < target:
        return 2
    low, high = 2, 4  # half(low) >= target; double until half(high) < target, then bisect (half falls with runs)
    while half(high) >= target:
        low, high = high, 2 * high
        if high > 2 ** 62:  # the limit is so close to δ / 2 that no practical number of runs reaches it
            return NEVER
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (middle, high) if half(middle) >= target else (low, middle)
    return int(high)


def _item_floor(comparison: Comparison, items: int | None) -> float:
    """The interval's variance left with infinitely many runs at ``items`` items: the item part (0 for a
    comparison without recorded parts)."""
    if comparison.run_variance is None or comparison.item_variance is None:
        return 0.0
    return max(comparison.item_variance, 0.0) * comparison.items / (comparison.items if items is None else items)


def _projected_variances(comparison: Comparison, runs: int, items: int | None,
                         run_scale: float = 1.0) -> tuple[float, float, float] | None:
    """The interval's variance, the effect's and the interval variance's degrees of freedom at
    ``runs`` runs per arm and ``items`` items (default: the comparison's), projected from its parts
    (the module's doc): ``run·n/runs + item·I/items + 2·interaction·n·I/(runs·items)`` for the interval
    (each one-way jackknife holds one share of the interaction), the same with the interaction once
    for the effect; the run part also times ``run_scale``. The degrees of freedom are
    Welch-Satterthwaite's of the interval's two jackknifes (the runs' with ``runs - 1``, the items'
    with ``items - 1``), the precision with which the interval's width is estimated there. A
    comparison from before the interaction was recorded (``interaction_variance`` ``None``) scales
    its two one-way parts by runs and by items; one without parts projects the interval's whole
    variance as the runs' (both variances then alike, at ``runs - 1`` degrees of freedom, as before).
    ``None`` when it cannot be said (one run, an unbounded interval)."""
    n = _fewest(comparison)
    if n < 2 or not (np.isfinite(comparison.low) and np.isfinite(comparison.high)):
        return None
    items = comparison.items if items is None else items
    if comparison.run_variance is None or comparison.item_variance is None:
        half = (comparison.high - comparison.low) / 2
        variance = run_scale * (half / _scipy_stats.t.ppf(0.5 + comparison.confidence / 2, n - 1)) ** 2 * n / runs
        return float(variance), float(variance), float(runs - 1)
    run = run_scale * max(comparison.run_variance, 0.0) * n / runs
    item = max(comparison.item_variance, 0.0) * comparison.items / items
    if comparison.interaction_variance is None:
        return float(run + item), float(run + item), float(runs - 1)
    both = max(comparison.interaction_variance, 0.0) * n * comparison.items / (runs * items)
    run_jack, item_jack = run + both, item + both
    interval = run_jack + item_jack
    spread = run_jack ** 2 / (runs - 1) + (item_jack ** 2 / (items - 1) if items > 1 else 0.0)
    dof = interval ** 2 / spread if spread > 0 else float(runs - 1)
    return float(interval), float(run + item + both), float(dof)


def _projected_sd(comparison: Comparison, runs: int, items: int | None, run_scale: float = 1.0):
    """The standard error of the interval at ``runs`` runs and ``items`` items
    (:func:`_projected_variances`), ``None`` when it cannot be said."""
    variances = _projected_variances(comparison, runs, items, run_scale)
    return None if variances is None else float(np.sqrt(variances[0]))


def power(comparison: Comparison, runs: int, effect: float | None = None, items: int | None = None,
          run_scale: float = 1.0) -> float | None:
    """The chance that the same comparison at ``runs`` runs per arm and ``items`` test items (default:
    the comparison's) finds its interval above 0 if the true effect were ``effect`` (δ, the
    comparison's smallest effect that matters, unless given) and the spread were what it was here,
    the interval being still the one of ``runs - 1`` degrees of freedom: Student's noncentral t of
    noncentrality ``effect / sd``, ``sd`` the effect's standard deviation projected from the
    comparison's parts, against the critical value ``t · se / sd``, ``se`` the interval's projected
    standard error (the jackknife's interval counts the run x item part twice, so ``se ≥ sd``), with
    the degrees of freedom of the interval's variance (Welch-Satterthwaite's of its run and item
    jackknifes: ``runs - 1`` where the runs dominate, more where the items or the run x item part
    do, and then the interval's width is known better than its t quantile assumes). Without the
    interaction part (older files, parts not recorded) this is the earlier noncentral t at
    ``runs - 1`` degrees of freedom with ``se = sd``. So the power tends to about
    ``(1 - confidence) / 2``, or less, as the effect tends to 0. ``run_scale`` multiplies the run
    part, for the power at a bound of the run spread (:func:`run_spread_bounds`). ``None`` when it
    cannot be said (one run, an unbounded interval, no effect)."""
    integer("runs", runs, low=2, high=100_000)
    integer("items", items, low=1, optional=True)
    number("run_scale", run_scale, low=0, open_low=True)
    effect = _effect_size("effect", effect if effect is not None else comparison.smallest_effect)
    variances = _projected_variances(comparison, runs, items, run_scale)
    if effect is None or variances is None:
        return None
    interval_variance, effect_variance, dof = variances
    if effect_variance <= 0:
        return 1.0
    sd = np.sqrt(effect_variance)
    quantile = _scipy_stats.t.ppf(0.5 + comparison.confidence / 2, runs - 1) * np.sqrt(interval_variance) / sd
    return float(_scipy_stats.nct.sf(quantile, dof, effect / sd))


def power_at_delta(comparison: Comparison, items: int | None = None) -> float | None:
    """The power of the comparison at its own runs per arm (the fewer of the two arms' when unpaired)
    and items (unless ``items`` is given) if the true effect were its δ: :func:`power` at
    ``runs = comparison.n``, the figure a page can print beside each verdict (how likely this design
    was to find an effect of the smallest size that matters). ``None`` without δ, with one run or an
    unbounded interval."""
    n = _fewest(comparison)
    return None if n < 2 else power(comparison, n, items=items)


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
        failed = [int(r) for r in np.flatnonzero(~np.isfinite(arr).all(axis=(1, 2)))]
        raise ValueError(f"{name} holds a NaN or an infinite value in run{'s' if len(failed) > 1 else ''} "
                         f"{', '.join(map(str, failed))}: a failed run (thesislib.stats.failed_runs), which a "
                         "comparison never drops silently; flag it, and compare the other runs as a comparison "
                         "that says so")
    return arr


def _flag_failed(validation, trivial, lower_is_better: bool, runs: tuple[int, int]) -> tuple:
    """The comparison's ``failed_runs``: the rule of :func:`failed_runs` on each arm's per-run
    ``validation`` scores (``(better, worse)``, each ``(runs,)`` or ``(runs, items)``), against
    ``trivial`` (the trivial predictor's validation score) where given. The compared scores
    themselves are finite (a non-finite one is refused, naming its run), so without ``validation``
    no run has failed: ``()``."""
    if validation is None:
        if trivial is not None:
            raise ValueError("trivial is compared with each run's validation score: pass validation=(better, worse)")
        return ()
    if not isinstance(validation, (tuple, list)) or len(validation) != 2:
        raise ValueError("validation must be a pair (expected_better's, expected_worse's) of per-run validation "
                         "scores")
    flagged = []
    for arm, values, n in zip(("expected_better", "expected_worse"), validation, runs):
        if np.shape(values)[:1] != (n,):
            raise ValueError(f"validation scores of {arm} must have one row per run ({n}), got shape "
                             f"{np.shape(values)}")
        flagged += [(arm, run, f"validation {why}") for run, why in
                    failed_runs(values, trivial, lower_is_better=lower_is_better).items()]
    return tuple(flagged)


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


def _both_jackknife(loo_items: np.ndarray) -> float:
    """``J_RI`` of the module's doc for a statistic that is the mean over runs of a per-run value, from
    ``loo_items`` ``(runs, items)``: each run's value without item i. The delete-both values are then
    ``θ₋ᵣ₋ᵢ = (Σ_r' g_r'i − g_ri) / (R − 1)``, whose double-centring is that of ``g`` over ``−(R − 1)``, so
    ``J_RI = (I − 1) / (R·I·(R − 1)) · Σ_ri (g_ri − g_r· − g_·i + g_··)²`` (for a mean of ``d_ri``:
    ``MS_e / (R·I)``)."""
    g = np.asarray(loo_items, dtype=float)
    runs, items = g.shape
    if runs < 2 or items < 2:
        return 0.0
    centred = g - g.mean(0, keepdims=True) - g.mean(1, keepdims=True) + g.mean()
    return float((items - 1) / (runs * items * (runs - 1)) * np.sum(centred ** 2))


def _three_parts(run_jack: float, item_jack: float, both_jack: float, run_dof: int,
                 item_dof: int) -> tuple[float, float, float]:
    """The run, item and run x item parts of the module's doc from the one-way jackknifes ``J_R``,
    ``J_I`` and the delete-both ``J_RI``: ``J_R − J_RI``, ``J_I − J_RI``, ``J_RI``; a part estimated
    negative is 0 and its mean square is pooled into the residual's (weights: the degrees of freedom
    ``run_dof``, ``item_dof`` and their product), as long as one is."""
    mean_square = {"run": run_jack, "item": item_jack}
    dofs = {"run": float(run_dof), "item": float(item_dof)}
    residual, residual_dof = both_jack, float(run_dof * item_dof)
    pooled = set()
    while True:
        below = [k for k in ("run", "item") if k not in pooled and mean_square[k] < residual]
        if not below:
            break
        k = min(below, key=lambda key: mean_square[key])  # the most negative first
        residual = (dofs[k] * mean_square[k] + residual_dof * residual) / (dofs[k] + residual_dof)
        residual_dof += dofs[k]
        pooled.add(k)
    part = lambda k: 0.0 if k in pooled else float(mean_square[k] - residual)
    return part("run"), part("item"), float(max(residual, 0.0))


def _compare(better, worse, score, width, lower_is_better, paired, confidence, n_boot, seed, method,
             dof_rule, smallest_effect, thesis_effect, single_run, validation=None, trivial=None) -> Comparison:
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
    failed = _flag_failed(validation, trivial, lower_is_better, (a.shape[0], b.shape[0]))
    sign = -1.0 if lower_is_better else 1.0
    items = a.shape[1]
    sums_a, sums_b = a.sum(axis=1), b.sum(axis=1)  # (runs, width)
    # each paired seed's difference of the two arms' scores over all items (per_run_differences)
    differences = tuple(float(x) for x in sign * (score(sums_a, items) - score(sums_b, items))) if paired else None
    full = lambda sa, sb, n: sign * (score(sa, n).mean(-1) - score(sb, n).mean(-1))
    effect = float(full(sums_a, sums_b, items))
    runs = a.shape[0] if paired else (a.shape[0], b.shape[0])
    fewest = min(a.shape[0], b.shape[0])
    # one run of one arm against several of the other, unpaired: that arm's run spread is unknown
    unknown_spread = fewest < 2 and max(a.shape[0], b.shape[0]) > 1
    dof = run_part = item_part = both_part = None

    if method == "jackknife":
        parts, dofs = [], []
        ra, rb = score(sums_a, items), score(sums_b, items)  # per-run scores
        if items > 1:  # each run's score without item i (the item deleted from both arms): (runs, items)
            la = score(sums_a[:, None] - a, items - 1)
            lb = score(sums_b[:, None] - b, items - 1)
            parts.append(_jackknife_var(sign * (la.mean(0) - lb.mean(0))))
            dofs.append(items - 1)
        item_part = parts[0] if parts else 0.0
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
        if not unknown_spread:
            run_jack = float(variance - item_part)
            if fewest < 2 or items < 2:  # one run, or one item: no run x item part to tell apart
                run_part, item_part, both_part = run_jack, float(item_part), 0.0
            else:
                groups = [sign * (la - lb)] if paired else [la, lb]  # deleting a run from both arms, or each's own
                both = sum(_both_jackknife(g) for g in groups)
                run_dof = sum(len(g) - 1 for g in groups)
                run_part, item_part, both_part = _three_parts(run_jack, float(item_part), both, run_dof, items - 1)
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
    if run_part is None:
        item_part = None
    return Comparison(effect, float(low), float(high), runs, items, said, method, float(confidence), delta, thesis, dof,
                      run_part, item_part, both_part, differences, failed)


def compare(expected_better, expected_worse, *, lower_is_better: bool = False, paired: bool = True,
            confidence: float = 0.95, n_boot: int = 10_000, seed: int = 0, method: str = "jackknife",
            dof: str = "runs", weights=None, smallest_effect: float | None = None,
            thesis_effect: float | None = None, single_run: str = EXPLORATORY, validation=None,
            trivial=None) -> Comparison:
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
    validation, trivial : optional
        The hook of :func:`failed_runs`: ``validation`` is ``(better, worse)``, each arm's per-run
        validation scores (``(runs,)`` or ``(runs, items)``, in the metric's direction), and
        ``trivial`` a trivial predictor's validation score (one number, or one per run); a run whose
        validation score is not finite, or worse than ``trivial``, is flagged in ``failed_runs``
        and kept. A non-finite score among the compared ones is refused, naming its run.

    Returns
    -------
    Comparison
        ``effect``, ``low``, ``high``, ``n`` (runs per arm), ``items`` and ``verdict``; paired, also
        ``run_differences`` (one per seed), and ``failed_runs``.
    """
    options = dict(confidence=confidence, n_boot=n_boot, seed=seed, method=method, dof_rule=dof,
                   smallest_effect=smallest_effect, thesis_effect=thesis_effect, single_run=single_run,
                   validation=validation, trivial=trivial)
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
               single_run: str = EXPLORATORY, validation=None, trivial=None) -> Comparison:
    """:func:`compare` for F1 from counts: each arm is ``(runs, items, 3)`` of ``tp, fp, fn`` per
    item (scene), and a run's F1 is that of its counts summed over items (the thesis's data-set F1;
    0/0 counts as 1, nothing to find and nothing claimed), never a mean of per-scene F1.
    ``validation`` and ``trivial``: the failed-run hook of :func:`compare` (per-run validation F1)."""
    options = dict(confidence=confidence, n_boot=n_boot, seed=seed, method=method, dof_rule=dof,
                   smallest_effect=smallest_effect, thesis_effect=thesis_effect, single_run=single_run,
                   validation=validation, trivial=trivial)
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


def compare_percentile(expected_better, expected_worse, q: float, *, lower_is_better: bool = False,
                       confidence: float = 0.95, n_boot: int = 4000, seed: int = 0,
                       smallest_effect: float | None = None, thesis_effect: float | None = None,
                       min_runs: int = 20) -> Comparison:
    """The difference of the ``q``-th percentiles over runs of each run's mean score (``(runs,
    items)``, runs paired by seed and the items the same for both arms): Figure 4.8's reading, the
    20th percentile of the runs at one time, beside the mean that :func:`compare` tests.

    A percentile is not smooth, so the delete-one jackknife of :func:`compare` does not apply; the
    interval is the two-way percentile bootstrap (the same run and item draws for both arms, runs
    and items resampled independently, ``n_boot`` draws from ``seed``). At a few runs that
    bootstrap is too narrow (the module's doc), and a low percentile of five runs is mostly the
    best run's, so below ``min_runs`` runs the row is ``"exploratory"`` (its numbers, no verdict);
    fewer than 2 runs or items give an unbounded interval."""
    number("q", q, low=0, high=100)
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    integer("n_boot", n_boot, low=100)
    a, b = (np.asarray(x, dtype=float) for x in (expected_better, expected_worse))
    if a.ndim != 2 or a.shape != b.shape:
        raise ValueError(f"expected_better and expected_worse must have the same shape (runs, items); got {a.shape} "
                         f"and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("the scores must be finite")
    sign = -1.0 if lower_is_better else 1.0
    stat = lambda r, i: sign * (np.percentile(a[np.ix_(r, i)].mean(1), q) - np.percentile(b[np.ix_(r, i)].mean(1), q))
    runs, items = a.shape
    effect = float(stat(np.arange(runs), np.arange(items)))
    low, high = -np.inf, np.inf
    if runs >= 2 and items >= 2:
        rng = np.random.default_rng(seed)
        draws = np.array([stat(rng.integers(runs, size=runs), rng.integers(items, size=items)) for _ in range(n_boot)])
        low, high = (float(x) for x in np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2]))
    delta, thesis = _effect_size("smallest_effect", smallest_effect), _effect_size("thesis_effect", thesis_effect)
    said = verdict(low, high, delta, thesis) if runs >= integer("min_runs", min_runs, low=2) else EXPLORATORY
    return Comparison(effect, low, high, int(runs), int(items), said, "bootstrap", float(confidence), delta, thesis)


def compare_successes(expected_better, expected_worse, *, paired: bool = True, clusters=None,
                      smallest_effect: float | None = None, thesis_effect: float | None = None,
                      confidence: float = 0.95, single_run: str = EXPLORATORY, validation=None,
                      trivial=None) -> Comparison:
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

    Paired, the comparison carries each seed's difference of success rates (``run_differences``;
    one value with one run); ``validation`` and ``trivial``: the failed-run hook of :func:`compare`.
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
                       smallest_effect=delta, thesis_effect=thesis, validation=validation, trivial=trivial)
    failed = _flag_failed(validation, trivial, False, (1, 1))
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
    return Comparison(effect, float(low), float(high), 1, items, said, method, float(confidence), delta, thesis, None,
                      run_differences=(effect,) if paired else None, failed_runs=failed)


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
    runs and ``items`` items, by the two-way jackknife of :func:`compare`; ``run_variance``,
    ``item_variance`` and ``interaction_variance`` as in :class:`Comparison` (with ``run_mean``; else
    the one-way jackknifes and ``None``; all ``None`` for an unbounded interval); ``run_values``: with
    ``run_mean``, each run's value on all items (for an estimate of a paired difference, the
    per-seed differences a :class:`Comparison` made from it carries as ``run_differences``), else
    ``None``. The parts and the run values are not part of :meth:`as_dict`."""

    value: float
    low: float
    high: float
    n: int
    items: int
    confidence: float
    run_variance: float | None = None
    item_variance: float | None = None
    interaction_variance: float | None = None
    run_values: tuple[float, ...] | None = None

    def as_dict(self) -> dict:
        return {"value": self.value, "low": self.low, "high": self.high, "n": self.n, "items": self.items,
                "confidence": self.confidence}

    def __str__(self) -> str:
        return f"{self.value:.3g} [{self.low:.3g}, {self.high:.3g}]"


def estimate(statistic, runs: int, items: int, confidence: float = 0.95, *, run_mean: bool = False) -> Estimate:
    """The interval of a statistic of one arm (or of a difference computed inside it) that is not a
    sum over items: a ratio of counts, an AUC, a correlation of maps.

    ``statistic(run_indices, item_indices)`` returns the statistic of those runs and items (the
    mean over the runs of each run's value). Its variance is the sum of a delete-one-item and a
    delete-one-run jackknife, with Student's t at the runs' degrees of freedom (the items' with a
    single run), as :func:`compare` does. The interval is unbounded when neither part varies, and
    when the statistic is undefined (not finite) on the full sample or in any leave-one-out: an
    AUC whose positives all lie in one sequence is no more certain for it.

    With ``run_mean`` (the statistic *is* the mean over runs of a per-run value, as said above),
    each run's value is taken once on all items and once without each item (``runs · (items + 1)``
    calls on one run each, the cost of the delete-one-item jackknife), from which the leave-outs
    and the delete-both values follow, and the estimate records the three variance parts of the
    module's doc (run, item, run x item) and each run's value (``run_values``). Without it, the
    parts recorded are the two one-way jackknifes and no interaction.
    """
    for name, value in (("runs", runs), ("items", items)):
        integer(name, value, low=1)
    number("confidence", confidence, low=0, high=1, open_low=True, open_high=True)
    all_runs, all_items = np.arange(runs), np.arange(items)
    value = float(statistic(all_runs, all_items))
    per_item = None  # with run_mean: each run's value without item i, (runs, items)
    run_values = None
    if run_mean:
        per_run = np.array([statistic(np.array([r]), all_items) for r in range(runs)], dtype=float)
        run_values = tuple(float(x) for x in per_run)
        if items > 1:
            per_item = np.array([[statistic(np.array([r]), np.delete(all_items, i)) for i in range(items)]
                                 for r in range(runs)], dtype=float)
        item_outs = None if per_item is None else per_item.mean(0)
        run_outs = None if runs < 2 else np.array([np.delete(per_run, r).mean() for r in range(runs)])
    else:
        item_outs = None if items < 2 else np.array([statistic(all_runs, np.delete(all_items, i))
                                                      for i in range(items)], dtype=float)
        run_outs = None if runs < 2 else np.array([statistic(np.delete(all_runs, r), all_items)
                                                   for r in range(runs)], dtype=float)
    unbounded = Estimate(value, -np.inf, np.inf, int(runs), int(items), float(confidence), run_values=run_values)
    leave_outs = [x for x in (item_outs, run_outs) if x is not None]
    if not np.isfinite(value) or any(not np.all(np.isfinite(x)) for x in leave_outs) or \
            (per_item is not None and not np.all(np.isfinite(per_item))):
        return unbounded
    item_jack = 0.0 if item_outs is None else _jackknife_var(item_outs)
    run_jack = 0.0 if run_outs is None else _jackknife_var(run_outs)
    variance = item_jack + run_jack
    dof = runs - 1 if runs > 1 else items - 1
    if variance <= 0 or dof < 1:
        return unbounded
    if not run_mean:
        parts = (run_jack, item_jack, None)
    elif runs < 2 or items < 2:  # no run x item part to tell apart
        parts = (run_jack, item_jack, 0.0)
    else:
        parts = _three_parts(run_jack, item_jack, _both_jackknife(per_item), runs - 1, items - 1)
    half = _scipy_stats.t.ppf(0.5 + confidence / 2, dof) * np.sqrt(variance)
    return Estimate(value, value - half, value + half, int(runs), int(items), float(confidence), *parts, run_values)


def verdict_of(estimate_of_difference: Estimate, smallest_effect: float | None = None,
               thesis_effect: float | None = None) -> str:
    """One of :data:`VERDICTS` for an :class:`Estimate` of a difference that a claim expects to be
    positive."""
    return verdict(estimate_of_difference.low, estimate_of_difference.high, smallest_effect, thesis_effect)


# --------------------------------------------------------------------------- seeds that misbehave

SEED_TEST_MIN_RUNS = 6
"""Paired seeds from which :func:`seeds_agree` compares the sign-flip test with the interval: below,
the smallest one-sided sign-flip p (``2^-n``: 1/32 at 5 seeds) cannot reach 2.5 %, so the test could
never exclude 0 and its disagreement would say nothing."""

SIGN_FLIP_EXACT_RUNS = 20
"""Up to this many differences :func:`sign_flip_p` enumerates all ``2^n`` sign assignments."""

SCORES = ("mean", "f1")


def failed_runs(values, trivial=None, *, lower_is_better: bool = False) -> dict[int, str]:
    """The runs that failed, by one rule declared once, for notebooks to flag (print, mark on the
    page) and never to drop silently: a comparison without a failed run is another comparison, and
    must say so.

    A run fails when its score is not finite (NaN or infinite: a training that diverged), or, with
    ``trivial`` (the score of a trivial predictor on validation, such as the mean or the majority
    class: one number, or one per run), when its score is worse than it (strictly: higher with
    ``lower_is_better``, lower otherwise). ``values`` is ``(runs,)`` of validation scores, or
    ``(runs, items)``: a run with any non-finite item fails, and its score is the mean over items.
    Returns ``{run index: reason}`` in run order, empty when no run failed."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim not in (1, 2) or arr.shape[0] < 1:
        raise ValueError(f"values must have shape (runs,) or (runs, items), got {arr.shape}")
    rows = arr.reshape(arr.shape[0], -1)
    if trivial is not None:
        floor = np.broadcast_to(np.asarray(trivial, dtype=float), (rows.shape[0],)) if np.ndim(trivial) <= 1 \
            else None
        if floor is None or not np.all(np.isfinite(floor)):
            raise ValueError("trivial must be a finite number, or one per run")
    failed = {}
    for r, row in enumerate(rows):
        if not np.all(np.isfinite(row)):
            bad = row[~np.isfinite(row)][0]
            failed[r] = f"score is {'NaN' if np.isnan(bad) else 'infinite'}"
            continue
        score = float(row.mean())
        if trivial is not None and (score > floor[r] if lower_is_better else score < floor[r]):
            failed[r] = f"score {score:.4g} is worse than the trivial predictor's {float(floor[r]):.4g}"
    return failed


def per_run_differences(expected_better, expected_worse, *, score: str = "mean", lower_is_better: bool = False,
                        weights=None) -> np.ndarray:
    """Each paired run's difference of the two arms' scores, shape ``(runs,)``, scored as the
    comparison scores a run: ``score="mean"`` as :func:`compare` (arms ``(runs,)`` or ``(runs, items)``,
    a run's score the mean over items, or the ``weights``-weighted one; ``lower_is_better`` turns it
    to ``worse - better``; 0/1 outcomes give :func:`compare_successes`'s per-run rates), ``"f1"`` as
    :func:`compare_f1` (``(runs, items, 3)`` counts, a run's F1 that of its summed counts, or
    ``(runs, items, variants, 3)``: the mean over variants). Their mean is the comparison's effect;
    the page draws them as a strip of dots, one per seed."""
    if score not in SCORES:
        raise ValueError(f"score must be one of {', '.join(SCORES)}; got {score!r}")
    if score == "f1":
        if weights is not None or lower_is_better:
            raise ValueError("score='f1' takes neither weights nor lower_is_better")
        a, b = np.asarray(expected_better, dtype=float), np.asarray(expected_worse, dtype=float)
        if a.ndim == 4 and b.ndim == 4 and a.shape[2:] == b.shape[2:] and a.shape[3] == 3:
            run_f1 = lambda x: np.mean([f1_from_counts(x[:, :, v]) for v in range(x.shape[2])], axis=0)
        elif a.ndim == 4 or b.ndim == 4:
            raise ValueError(f"variant arms must both have shape (runs, items, variants, 3), got {a.shape} and "
                             f"{b.shape}")
        else:
            run_f1 = f1_from_counts
        fa, fb = run_f1(a), run_f1(b)
    else:
        a = _as_runs_items(expected_better, "expected_better", 1)[..., 0]
        b = _as_runs_items(expected_worse, "expected_worse", 1)[..., 0]
        if a.shape[1] != b.shape[1]:
            raise ValueError(f"both arms must be scored on the same items: {a.shape[1]} and {b.shape[1]} items")
        w = np.ones(a.shape[1]) if weights is None else np.asarray(weights, dtype=float)
        if w.ndim != 1 or len(w) != a.shape[1] or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(f"weights must be finite, non-negative, not all zero, of shape ({a.shape[1]},)")
        fa, fb = (a * w).sum(1) / w.sum(), (b * w).sum(1) / w.sum()
    if len(fa) != len(fb):
        raise ValueError(f"paired arms need as many runs each (the same seeds): {len(fa)} and {len(fb)}")
    return (fb - fa) if lower_is_better else (fa - fb)


ALTERNATIVES = ("greater", "less", "two-sided")


def sign_flip_p(differences, alternative: str = "greater", draws: int = 1 << 20, seed: int = 0) -> float:
    """The exact permutation p-value of the mean of per-run paired differences under random sign flips:
    if the two arms were exchangeable within each seed, each difference would be as likely to have
    either sign, so the ``2^n`` assignments of signs to ``|d_r|`` are equally likely. ``"greater"``:
    the share of assignments whose mean is at least the observed one (evidence that the first arm
    is better); ``"less"``: at most; ``"two-sided"``: whose absolute mean is at least the observed
    one's. Exact (all ``2^n`` enumerated) up to :data:`SIGN_FLIP_EXACT_RUNS` differences; beyond,
    ``draws`` random assignments (seeded) give ``(1 + hits) / (1 + draws)``, a valid p-value. The
    smallest attainable one-sided p is ``2^-n`` (all differences of one sign): 1/32 at 5 seeds, so
    no distribution-free test of 5 seeds reaches 2.5 %."""
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {', '.join(ALTERNATIVES)}; got {alternative!r}")
    d = np.asarray(differences, dtype=float).ravel()
    if len(d) < 1 or not np.all(np.isfinite(d)):
        raise ValueError("differences must be one or more finite numbers")
    integer("draws", draws, low=1)
    size = np.abs(d)
    observed = d.sum()
    tolerance = 1e-9 * max(float(size.sum()), 1e-300)  # sums that equal the observed one up to rounding count
    if len(d) <= SIGN_FLIP_EXACT_RUNS:
        sums = np.zeros(1)
        for x in size:  # every assignment's sum, by doubling: 2^n values
            sums = np.concatenate([sums + x, sums - x])
        total = len(sums)
        hits = lambda values: int(np.count_nonzero(values))
    else:
        rng = np.random.default_rng(seed)
        signs = rng.integers(0, 2, size=(draws, len(d))) * 2 - 1
        sums = signs @ size
        total = draws + 1
        hits = lambda values: 1 + int(np.count_nonzero(values))
    if alternative == "greater":
        return hits(sums >= observed - tolerance) / total
    if alternative == "less":
        return hits(sums <= observed + tolerance) / total
    return hits(np.abs(sums) >= abs(observed) - tolerance) / total


def seeds_agree(comparison: Comparison, differences) -> bool | None:
    """Whether the exact sign-flip test over seeds (:func:`sign_flip_p` of the per-run paired
    ``differences``, :func:`per_run_differences`) and the comparison's interval agree on excluding 0:
    both exclude it on the same side, or neither does, each side at the interval's one-sided level
    ``(1 - confidence) / 2``. ``None`` where it cannot be said: fewer than
    :data:`SEED_TEST_MIN_RUNS` paired seeds, unpaired runs, or differences whose number is not the
    comparison's runs. A ``False`` marks a comparison whose interval leans on the normality of a few
    seeds (one outlying seed, a skewed spread): read its verdict with the dots of the seeds."""
    d = np.asarray(differences, dtype=float).ravel()
    if not isinstance(comparison.n, int) or comparison.n < SEED_TEST_MIN_RUNS or len(d) != comparison.n:
        return None
    tail = (1 - comparison.confidence) / 2
    side_of_interval = 1 if comparison.low > 0 else (-1 if comparison.high < 0 else 0)
    side_of_test = 1 if sign_flip_p(d, "greater") <= tail else (-1 if sign_flip_p(d, "less") <= tail else 0)
    return side_of_interval == side_of_test
