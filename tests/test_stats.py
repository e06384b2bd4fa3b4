"""thesislib.stats: calibration on simulated data with run and item effects, orientation, pairing,
and the F1 route against summed counts."""

import functools

from dataclasses import replace

from scipy import stats

import numpy as np
import pytest

from thesislib.stats import (VERDICTS, Comparison, compare, compare_f1, compare_percentile, compare_successes, estimate,
                             f1_from_counts, family_confidence, runs_to_decide, sign_test_p, verdict)

TRIALS = 400


def hierarchical(rng, runs, items, effect=0.0, run_sd=1.0, item_sd=0.5, noise_sd=1.0, shared_run_sd=0.0):
    """Two arms on the same items: a per-run effect of each arm (and one shared by both arms of a
    seed), an item-by-arm effect and noise; the true effect of the first arm is ``effect``."""
    shared = rng.normal(0, shared_run_sd, (runs, 1))
    base = rng.normal(0, 1.0, (1, items)) + shared
    a = base + effect + rng.normal(0, run_sd, (runs, 1)) + rng.normal(0, item_sd, (1, items)) + rng.normal(0, noise_sd, (runs, items))
    b = base + rng.normal(0, run_sd, (runs, 1)) + rng.normal(0, noise_sd, (runs, items))
    return a, b


@pytest.mark.parametrize("runs", [3, 5, 10])
def test_false_agrees_on_null_data_is_at_most_nominal(runs):
    rng = np.random.default_rng(runs)
    agrees = sum(compare(*hierarchical(rng, runs, 30)).verdict == "agrees" for _ in range(TRIALS))
    # nominal one-sided rate 2.5 %: 10 of 400 (binomial sd about 3); the default measured about
    # 1.5 % here and Welch-Satterthwaite's degrees of freedom about 3.5 %, which this bound refuses
    assert agrees <= 13, f"{agrees} of {TRIALS} null comparisons said agrees"


@pytest.mark.parametrize("runs,items", [(3, 30), (5, 30), (10, 30), (10, 1), (4, 200)])
def test_interval_covers_the_true_effect_near_the_nominal_level(runs, items):
    rng = np.random.default_rng(100 + runs)
    hits = 0
    # one item per run is the (runs,) case: a per-item effect could not be told from the effect
    item_sd = 0.5 if items > 1 else 0.0
    for _ in range(TRIALS):
        c = compare(*hierarchical(rng, runs, items, effect=0.7, item_sd=item_sd))
        hits += c.low <= 0.7 <= c.high
    assert 0.92 * TRIALS <= hits <= 0.995 * TRIALS, f"coverage {hits / TRIALS:.3f}"


def test_items_alone_when_runs_agree():
    # one source of variance only: items (runs identical); the interval must still cover, at the
    # runs' degrees of freedom (conservative here: three equal runs are three runs, not certainty)
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(TRIALS):
        d = rng.normal(0.2, 1.0, 60)
        c = compare(np.tile(d, (3, 1)), np.zeros((3, 60)))
        hits += c.low <= 0.2 <= c.high
        assert c.dof == 2
    assert hits >= 0.95 * TRIALS


def test_power_on_a_clear_effect():
    rng = np.random.default_rng(11)
    agrees = sum(compare(*hierarchical(rng, 5, 30, effect=3.0)).verdict == "agrees" for _ in range(100))
    assert agrees >= 90


def test_percentile_bootstrap_is_too_narrow_at_three_runs():
    # why the jackknife t is the default: the percentile bootstrap over 3 runs says agrees far
    # more often than 2.5 % on null data (the same data for both methods)
    rng = np.random.default_rng(3)
    boot = jack = 0
    for _ in range(150):
        a, b = hierarchical(rng, 3, 20, item_sd=0.0)
        boot += compare(a, b, method="bootstrap", n_boot=1000, seed=1).verdict == "agrees"
        jack += compare(a, b).verdict == "agrees"
    assert boot > 2 * max(jack, 3), (boot, jack)


def test_orientation_and_verdicts():
    better, worse = np.array([0.80, 0.85, 0.90]), np.array([1.10, 1.20, 1.15])  # errors in metres
    c = compare(better, worse, lower_is_better=True)
    assert c.effect == pytest.approx(0.3) and c.verdict == "agrees" and c.low > 0 and c.n == 3
    assert compare(worse, better, lower_is_better=True).verdict == "differs"
    assert compare(worse, better).verdict == "agrees"  # higher is better: the larger errors "win"
    same = compare(np.array([0.5, 0.6, 0.4]), np.array([0.6, 0.4, 0.5]))
    assert same.verdict == "inconclusive" and same.low < 0 < same.high and same.effect == pytest.approx(0)


def test_a_single_run_is_judged_on_its_items():
    # an arm without seeds (a rule, an oracle): the items' interval at items - 1 degrees of freedom
    from scipy import stats

    d = np.array([0.8, 0.6, 0.85, 0.7])
    c = compare(d[None], np.zeros((1, 4)), single_run="judged")
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2
    assert c.dof == 3 and c.low == pytest.approx(d.mean() - half) and c.verdict == "agrees"
    # one trained model: the same interval, conditional on its seed, and no verdict
    seeded = compare(d[None], np.zeros((1, 4)))
    assert seeded.verdict == "exploratory" and seeded.low == c.low
    with pytest.raises(ValueError, match="single_run must be one of exploratory, judged"):
        compare(d[None], np.zeros((1, 4)), single_run="yes")
    # one item and one run: nothing to estimate a spread from
    single = compare(np.array([0.9]), np.array([0.1]), single_run="judged")
    assert single.verdict == "inconclusive" and single.low == -np.inf and single.high == np.inf
    # unpaired, one run against several: that run's spread is unknown
    assert compare(np.ones((1, 4)), np.zeros((3, 4)), paired=False).low == -np.inf


def test_no_spread_is_no_certainty():
    # three identical differences (a rounded score, say) give no estimate of the spread
    c = compare(np.array([0.5, 0.6, 0.7]), np.array([0.4, 0.5, 0.6]))
    assert c.effect == pytest.approx(0.1) and c.verdict == "inconclusive"


def test_pairing_removes_the_shared_seed_effect():
    rng = np.random.default_rng(5)
    a, b = hierarchical(rng, 5, 20, effect=0.5, run_sd=0.05, shared_run_sd=3.0)
    paired, unpaired = compare(a, b), compare(a, b, paired=False)
    assert paired.effect == pytest.approx(unpaired.effect)
    assert (paired.high - paired.low) < 0.3 * (unpaired.high - unpaired.low)
    assert unpaired.n == (5, 5)
    with pytest.raises(ValueError, match="paired arms need as many runs"):
        compare(a[:3], b)
    assert compare(a[:3], b, paired=False).n == (3, 5)


def test_f1_route_is_the_summed_count_f1():
    rng = np.random.default_rng(2)
    counts_a = rng.integers(0, 6, (4, 25, 3))
    counts_b = rng.integers(0, 6, (4, 25, 3))
    tp, fp, fn = counts_a.sum(1).T
    expected_a = 2 * tp / (2 * tp + fp + fn)
    np.testing.assert_allclose(f1_from_counts(counts_a), expected_a)
    c = compare_f1(counts_a, counts_b)
    assert c.effect == pytest.approx(expected_a.mean() - f1_from_counts(counts_b).mean())
    # not the mean of per-scene F1
    per_scene = 2 * counts_a[..., 0] / np.maximum(1, 2 * counts_a[..., 0] + counts_a[..., 1] + counts_a[..., 2])
    assert abs(per_scene.mean() - expected_a.mean()) > 1e-3
    # 0/0 counts as 1 (nothing to find, nothing claimed)
    assert f1_from_counts(np.zeros((1, 2, 3)))[0] == 1.0


def test_f1_comparison_is_calibrated_on_null_counts():
    rng = np.random.default_rng(9)
    agrees = 0
    for _ in range(200):
        p = rng.uniform(0.3, 0.7, (3, 1))  # a run's skill, the same law for both arms
        def arm():
            q = rng.uniform(0.3, 0.7, (3, 1))
            gt = rng.integers(1, 6, (3, 30))
            tp = rng.binomial(gt, q)
            return np.stack([tp, rng.poisson(2 * (1 - p), (3, 30)), gt - tp], axis=-1)
        agrees += compare_f1(arm(), arm()).verdict == "agrees"
    assert agrees <= 10


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="same items"):
        compare(np.zeros((3, 4)), np.zeros((3, 5)))
    with pytest.raises(ValueError, match="confidence must be a number in"):
        compare(np.zeros(3), np.zeros(3), confidence=1.5)
    with pytest.raises(ValueError, match="method must be one of jackknife, bootstrap"):
        compare(np.zeros(3), np.zeros(3), method="permutation")
    with pytest.raises(ValueError, match="NaN"):
        compare(np.array([0.1, np.nan, 0.2]), np.zeros(3))
    with pytest.raises(ValueError, match=r"\(runs, items, 3\)"):
        compare_f1(np.zeros((3, 4)), np.zeros((3, 4)))


def test_degrees_of_freedom_rules():
    # by hand: 3 paired runs with differences 1, 2, 3 and one item: mean 2, jackknife variance
    # s^2 / n = 1 / 3, t quantile at 2 degrees of freedom
    from scipy import stats

    c = compare(np.array([1.0, 2.0, 3.0]), np.zeros(3))
    half = stats.t.ppf(0.975, 2) * np.sqrt(1 / 3)
    assert c.effect == pytest.approx(2) and c.low == pytest.approx(2 - half) and c.high == pytest.approx(2 + half)
    # when items dominate, Welch-Satterthwaite's degrees of freedom give a narrower interval
    rng = np.random.default_rng(4)
    a, b = hierarchical(rng, 3, 100, effect=0.3, run_sd=0.02, item_sd=1.0, noise_sd=0.2)
    narrow, wide = compare(a, b, dof="satterthwaite"), compare(a, b)
    assert narrow.high - narrow.low < 0.7 * (wide.high - wide.low)
    with pytest.raises(ValueError, match="dof must be one of runs, satterthwaite"):
        compare(a, b, dof="kenward-roger")


def test_weighted_items_are_groups_of_their_members():
    """Frames given as their pairs' mean error, weighted by their pair counts: the effect is the
    difference of the pair-level means, and unit weights give the unweighted comparison."""
    rng = np.random.default_rng(3)
    counts = rng.integers(1, 6, size=12)
    pairs_a = [rng.normal(1.0, 0.3, size=(4, n)) for n in counts]  # 4 runs, per-frame pair errors
    pairs_b = [x + rng.normal(0.2, 0.1, size=x.shape) for x in pairs_a]
    frame_a = np.stack([x.mean(1) for x in pairs_a], axis=1)
    frame_b = np.stack([x.mean(1) for x in pairs_b], axis=1)
    c = compare(frame_a, frame_b, lower_is_better=True, weights=counts)
    pair_mean = lambda parts: np.mean(np.concatenate(parts, axis=1), axis=1).mean()
    assert c.effect == pytest.approx(pair_mean(pairs_b) - pair_mean(pairs_a))
    assert c.low < c.effect < c.high and c.items == 12
    plain, unit = compare(frame_a, frame_b, lower_is_better=True), compare(frame_a, frame_b, lower_is_better=True,
                                                                          weights=np.ones(12))
    assert (unit.effect, unit.low, unit.high) == pytest.approx((plain.effect, plain.low, plain.high))
    for bad in (np.ones(11), -np.ones(12), np.zeros(12)):
        with pytest.raises(ValueError, match="weights"):
            compare(frame_a, frame_b, weights=bad)


def test_f1_main_effect_over_variants():
    """Variants per run: the effect is the mean over variants of the F1 differences, each F1 from
    summed counts; one variant reduces to the plain F1 comparison."""
    rng = np.random.default_rng(4)
    on = rng.integers(0, 9, size=(3, 20, 4, 3))
    off = rng.integers(0, 9, size=(3, 20, 4, 3))
    c = compare_f1(on, off)
    f1 = lambda x: np.mean([[f1_from_counts(x[r:r + 1, :, v])[0] for v in range(4)] for r in range(3)])
    assert c.effect == pytest.approx(f1(on) - f1(off))
    single = compare_f1(on[:, :, :1], off[:, :, :1])
    plain = compare_f1(on[:, :, 0], off[:, :, 0])
    assert (single.effect, single.low, single.high) == pytest.approx((plain.effect, plain.low, plain.high))
    with pytest.raises(ValueError, match="variants"):
        compare_f1(on, off[:, :, :3])


# --------------------------------------------------------------------------- verdicts with δ and Δ

@pytest.mark.parametrize("low,high,delta,thesis,expected", [
    (-0.05, 0.05, 0.1, None, "negligible"),     # inside ±δ
    (-0.05, 0.05, 0.1, 0.24, "negligible"),     # negligible comes first
    (-0.3, -0.1, 0.1, 0.24, "differs"),         # the opposite direction
    (-0.039, 0.227, 0.1, 0.24, "smaller"),      # Table 4.2's case: the thesis's gain excluded from above
    (0.05, 0.2, None, 0.24, "smaller"),         # without δ, "smaller" needs L > 0
    (-0.05, 0.2, None, 0.24, "inconclusive"),
    (0.05, 0.3, 0.1, 0.24, "agrees"),           # above zero, and the thesis's effect inside
    (0.05, 0.3, None, None, "agrees"),
    (-0.2, 0.3, 0.1, 0.24, "inconclusive"),     # wide: nothing excluded
    (-0.15, 0.05, 0.1, None, "inconclusive"),   # a practical effect the other way is not excluded
    (-np.inf, np.inf, 0.1, 0.2, "inconclusive"),
])
def test_the_five_verdicts(low, high, delta, thesis, expected):
    assert verdict(low, high, delta, thesis) == expected
    assert expected in VERDICTS


def test_verdicts_refuse_nonpositive_effect_sizes():
    with pytest.raises(ValueError, match="smallest_effect must be None or a positive number"):
        verdict(0.1, 0.2, smallest_effect=0.0)
    with pytest.raises(ValueError, match="thesis_effect must be None or a positive number"):
        compare(np.ones(3), np.zeros(3), thesis_effect=-0.2)


def test_comparison_records_delta_and_reads_old_files():
    c = compare(np.array([1.0, 1.2, 0.9]), np.zeros(3), smallest_effect=0.1, thesis_effect=0.5)
    assert (c.smallest_effect, c.thesis_effect) == (0.1, 0.5)
    assert Comparison.from_dict(c.as_dict()) == c
    old = {"effect": 0.1, "low": -0.1, "high": 0.3, "n": 3, "items": 1, "verdict": "inconclusive",
           "method": "jackknife", "confidence": 0.95}
    read = Comparison.from_dict(old)
    assert read.smallest_effect is None and read.thesis_effect is None and read.dof is None
    assert read.judged(0.5, None).verdict == "negligible"


def test_degrees_of_freedom_do_not_jump_when_the_run_part_vanishes():
    # three identical runs in which the first arm wins 4 of 24 episodes: three runs, 2 degrees of
    # freedom, never the items' 23 (which said "agrees" while one more success said inconclusive)
    a, b = np.zeros((3, 24)), np.zeros((3, 24))
    a[:, :4] = 1
    identical = compare(a, b)
    a[0, 5] = 1
    more = compare(a, b)
    assert identical.dof == more.dof == 2
    assert identical.verdict == "inconclusive"
    assert identical.high - identical.low < more.high - more.low + 0.1


def test_family_confidence_is_bonferroni():
    assert family_confidence(1) == pytest.approx(0.95)
    assert family_confidence(9) == pytest.approx(1 - 0.05 / 9)
    with pytest.raises(ValueError, match="m must be a positive integer"):
        family_confidence(0)
    a, b = hierarchical(np.random.default_rng(1), 5, 30, effect=0.5)
    one, family = compare(a, b), compare(a, b, confidence=family_confidence(9))
    assert family.low < one.low and family.high > one.high and family.effect == one.effect


def test_runs_to_decide_from_the_observed_spread():
    from scipy import stats

    c = compare(np.array([1.0, 2.0, 3.0]), np.zeros(3), smallest_effect=0.5)
    n = runs_to_decide(c)
    sd = 1.0  # the differences 1, 2, 3 have standard deviation 1
    half = lambda runs: stats.t.ppf(0.975, runs - 1) * sd / np.sqrt(runs)
    assert half(n) < 0.25 <= half(n - 1)  # half of δ: every outcome is then decided
    assert runs_to_decide(c, smallest_effect=20.0) == 2
    assert runs_to_decide(compare(np.ones((1, 4)), np.zeros((1, 4)), single_run="judged")) is None  # one run
    assert runs_to_decide(c.judged(None, None)) is None  # no δ


def test_power_matches_a_simulation_of_the_same_t_interval():
    """power() against the fraction of simulated reruns whose interval excludes 0, for normal run
    differences of the spread that the given interval implies."""
    from scipy import stats

    from thesislib.stats import Comparison, power

    sd, delta = 2.0, 1.5
    half = stats.t.ppf(0.975, 4) * sd / np.sqrt(5)
    c = Comparison(0.3, 0.3 - half, 0.3 + half, 5, 1, "inconclusive", "jackknife", 0.95, smallest_effect=delta)
    rng = np.random.default_rng(0)
    for runs in (3, 10, 20):
        d = rng.normal(delta, sd, size=(20_000, runs))
        low = d.mean(1) - stats.t.ppf(0.975, runs - 1) * d.std(1, ddof=1) / np.sqrt(runs)
        assert abs(power(c, runs) - (low > 0).mean()) < 0.015, runs
    assert power(c, 10) < power(c, 20) and power(c, 10, effect=3.0) > power(c, 10)
    assert power(c.judged(None, None), 10) is None  # no effect to detect
    assert power(replace(c, n=1), 10) is None
    with pytest.raises(ValueError, match="runs"):
        power(c, 1)


def test_power_and_runs_to_decide_project_the_run_and_item_parts_separately():
    """compare() records three parts; more runs shrink the run and the run x item parts, more items
    the item and the run x item parts, so a spread that lies in the test items is not cured by runs."""
    from thesislib.stats import NEVER, power

    rng = np.random.default_rng(1)
    item_effects = rng.normal(0, 1.0, size=40)  # the items differ a lot, the runs hardly
    better = 0.3 + item_effects + rng.normal(0, 0.01, size=(5, 40))
    worse = np.zeros((5, 40)) + rng.normal(0, 0.01, size=(5, 40))
    c = compare(better, worse, smallest_effect=0.2)
    assert c.item_variance > 100 * max(c.run_variance, c.interaction_variance) > 0
    assert Comparison.from_dict(c.as_dict()) == c
    assert runs_to_decide(c) is NEVER  # the items' part alone keeps the interval wider than δ
    assert runs_to_decide(c, items=4000) < 50  # a hundred times the items decides it
    assert power(c, 10, items=400) > power(c, 10) > 0
    assert power(c, 1000) - power(c, 10) < 0.1 and power(c, 1000) < 0.3  # runs hardly help here (a smaller t)


def _anova(d):
    """The classical two-way mean squares of a runs x items matrix (one value per cell)."""
    runs, items = d.shape
    row, col, grand = d.mean(1, keepdims=True), d.mean(0, keepdims=True), d.mean()
    ms_run = items * np.sum((row - grand) ** 2) / (runs - 1)
    ms_item = runs * np.sum((col - grand) ** 2) / (items - 1)
    ss_e = np.sum((d - row - col + grand) ** 2)
    return ms_run, ms_item, ss_e / ((runs - 1) * (items - 1)), ss_e


def _model(rng, runs, items, run_sd, item_sd, noise_sd, effect=0.0):
    """Paired differences d_ri = effect + a_r + b_i + e_ri of the module's doc."""
    return (effect + rng.normal(0, run_sd, (runs, 1)) + rng.normal(0, item_sd, (1, items))
            + rng.normal(0, noise_sd, (runs, items)))


def test_the_three_parts_of_a_mean_are_the_two_way_anova_components():
    """For per-item scores the delete-one-run, delete-one-item and delete-both jackknifes are the
    random-effects ANOVA's mean squares over R·I: the parts are (MS_run − MS_e)/(R·I),
    (MS_item − MS_e)/(R·I), MS_e/(R·I), adding up to the interval's variance with the residual twice;
    a part whose mean square falls below the residual's is 0 and pooled into it."""
    rng = np.random.default_rng(8)
    d = _model(rng, 6, 15, 0.5, 0.4, 1.0, effect=0.3)
    ms_run, ms_item, ms_e, _ = _anova(d)
    assert ms_run > ms_e and ms_item > ms_e
    c = compare(d, np.zeros_like(d))
    cells = d.size
    assert c.run_variance == pytest.approx((ms_run - ms_e) / cells)
    assert c.item_variance == pytest.approx((ms_item - ms_e) / cells)
    assert c.interaction_variance == pytest.approx(ms_e / cells)
    interval = ((c.high - c.low) / 2 / stats.t.ppf(0.975, 5)) ** 2
    assert c.run_variance + c.item_variance + 2 * c.interaction_variance == pytest.approx(interval)
    # the same data as two arms, paired: the same parts; unit weights: the same too
    other = rng.normal(size=d.shape)
    assert compare(d + other, other).interaction_variance == pytest.approx(c.interaction_variance)
    assert compare(d, 0 * d, weights=np.ones(15)).run_variance == pytest.approx(c.run_variance)
    # no run effect here: MS_run < MS_e, so the run part is 0 and its sum of squares joins the residual's
    flat = _model(np.random.default_rng(2), 5, 30, 0.0, 0.5, 1.0)
    ms_run, ms_item, ms_e, ss_e = _anova(flat)
    assert ms_run < ms_e < ms_item
    pooled = (4 * ms_run + ss_e) / (4 + 4 * 29)
    p = compare(flat, np.zeros_like(flat))
    assert p.run_variance == 0.0 and p.interaction_variance == pytest.approx(pooled / flat.size)
    assert p.item_variance == pytest.approx((ms_item - pooled) / flat.size)
    # one item: no interaction to tell from the runs; one run: none to tell from the items
    assert compare(np.array([1.0, 2.0, 4.0]), np.zeros(3)).interaction_variance == 0.0
    single = compare(d[:1], np.zeros((1, 15)), single_run="judged")
    assert single.run_variance == single.interaction_variance == 0.0 and single.item_variance > 0


def test_the_delete_both_jackknife_of_a_ratio_statistic():
    """compare_f1's run x item part is the double-centred delete-both jackknife of the module's doc,
    computed here by brute force: each run and each item left out in turn, F1 from summed counts."""
    rng = np.random.default_rng(6)
    found = rng.integers(2, 12, (1, 9))  # objects per scene; a run's skill and a scene's difficulty for each arm

    def arm():
        p = 1 / (1 + np.exp(-(rng.normal(0, 0.8, (4, 1)) + rng.normal(0, 0.8, (1, 9)))))
        tp = rng.binomial(found, p)
        return np.stack([tp, rng.poisson(1.0, (4, 9)), found - tp], axis=-1)
    a, b = arm(), arm()
    c = compare_f1(a, b)
    effect = lambda runs, items: (f1_from_counts(a[np.ix_(runs, items)]).mean()
                                  - f1_from_counts(b[np.ix_(runs, items)]).mean())
    runs, items = np.arange(4), np.arange(9)
    m = np.array([[effect(np.delete(runs, r), np.delete(items, i)) for i in items] for r in runs])
    centred = m - m.mean(0) - m.mean(1)[:, None] + m.mean()
    both = 3 * 8 / 36 * np.sum(centred ** 2)
    jack = lambda v: (len(v) - 1) / len(v) * np.sum((v - v.mean()) ** 2)
    run_jack = jack(np.array([effect(np.delete(runs, r), items) for r in runs]))
    item_jack = jack(np.array([effect(runs, np.delete(items, i)) for i in items]))
    assert run_jack > both and item_jack > both  # nothing pooled with this seed
    assert c.interaction_variance == pytest.approx(both)
    assert c.run_variance == pytest.approx(run_jack - both) and c.item_variance == pytest.approx(item_jack - both)
    # estimate() of a mean over runs records the same parts as compare() does
    d = _model(rng, 5, 12, 0.5, 0.5, 1.0)
    e = estimate(lambda r, i: d[np.ix_(r, i)].mean(), 5, 12, run_mean=True)
    plain = compare(d, np.zeros_like(d))
    assert (e.run_variance, e.item_variance, e.interaction_variance) == pytest.approx(
        (plain.run_variance, plain.item_variance, plain.interaction_variance))
    assert (e.low, e.high) == pytest.approx((plain.low, plain.high))
    assert estimate(lambda r, i: d[np.ix_(r, i)].mean(), 5, 12).interaction_variance is None
    # unpaired arms: each arm's own run and run x item parts, the items' shared
    u = compare(d, _model(rng, 3, 12, 0.5, 0.5, 1.0), paired=False)
    assert all(np.isfinite(x) and x >= 0 for x in (u.run_variance, u.item_variance, u.interaction_variance))


def _half(c):
    return (c.high - c.low) / 2


def _projected_half(c, runs):
    from thesislib.stats import _projected_sd

    return stats.t.ppf(0.5 + c.confidence / 2, runs - 1) * _projected_sd(c, runs, None)


# (run sd, item sd, residual sd, items, δ) of the paired differences; 5 pilot runs
SIZING_CASES = {"residual only": (0.0, 0.0, 1.0, 44, 0.11), "run-dominated": (1.0, 0.1, 0.5, 44, 1.0),
                "item-dominated": (0.05, 1.0, 0.3, 44, 0.3)}


def _true_parts(run_sd, item_sd, noise_sd, runs, items, delta):
    """The comparison whose parts are the model's own at ``runs`` x ``items``."""
    run, item, both = run_sd ** 2 / runs, item_sd ** 2 / items, noise_sd ** 2 / (runs * items)
    h = stats.t.ppf(0.975, runs - 1) * np.sqrt(run + item + 2 * both)
    return Comparison(0.0, -h, h, runs, items, "inconclusive", "jackknife", 0.95, delta, None, runs - 1.0,
                      run, item, both)


@pytest.mark.parametrize("case", list(SIZING_CASES))
def test_runs_to_decide_matches_simulated_half_widths(case):
    """Issue 45's check: 5 pilot runs of paired differences with a run effect, an item effect and a
    run x item residual (the module's doc); the runs that runs_to_decide asks for (the median over
    pilots: one pilot of 5 runs estimates its parts with few degrees of freedom), or 100 runs where
    no number decides; at those runs the projected half-width is within 25 % of the mean half-width
    of intervals simulated there. The item-dominated case says NEVER, and the simulated half-width
    indeed stays above δ/2. With the model's own parts the projection is within 5 %."""
    from thesislib.stats import NEVER

    run_sd, item_sd, noise_sd, items, delta = SIZING_CASES[case]
    rng = np.random.default_rng(45)
    pilots = [compare(_model(rng, 5, items, run_sd, item_sd, noise_sd), np.zeros((5, items)), smallest_effect=delta)
              for _ in range(160)]
    wanted = np.array([runs_to_decide(c) for c in pilots], dtype=float)
    median = np.median(wanted)
    runs = 100 if median == NEVER else int(median)
    simulated = np.mean([_half(compare(d, np.zeros_like(d))) for d in
                         (_model(rng, runs, items, run_sd, item_sd, noise_sd) for _ in range(150))])
    projected = np.median([_projected_half(c, runs) for c in pilots])
    assert abs(projected / simulated - 1) < 0.25, (runs, projected, simulated)
    exact = _true_parts(run_sd, item_sd, noise_sd, 5, items, delta)
    assert abs(_projected_half(exact, runs) / simulated - 1) < 0.05, (runs, _projected_half(exact, runs), simulated)
    if case == "item-dominated":
        assert np.mean(wanted == NEVER) > 0.95 and runs_to_decide(exact) is NEVER
        assert simulated > delta / 2 and runs_to_decide(exact, items=40 * items) < NEVER  # more items would
    else:
        assert median < NEVER and simulated < 1.25 * delta / 2
        assert runs_to_decide(exact) < 200
    if case == "residual only":  # the old projection (the item jackknife as if no runs shrank it) said 10 000
        old = replace(pilots[0], run_variance=pilots[0].run_variance + pilots[0].interaction_variance,
                      item_variance=pilots[0].item_variance + pilots[0].interaction_variance,
                      interaction_variance=None)
        assert runs_to_decide(old) is NEVER and 40 < runs_to_decide(exact) < 80


def test_power_with_three_parts_matches_simulation():
    """power() of the model's own parts against the share of simulated intervals above 0 at the true
    effect, for a mixed case and one where the run x item residual dominates."""
    from thesislib.stats import power, power_at_delta

    rng = np.random.default_rng(12)
    for run_sd, item_sd, noise_sd, items, effect in ((0.3, 0.1, 1.0, 20, 0.4), (0.0, 0.0, 1.0, 44, 0.08)):
        c = _true_parts(run_sd, item_sd, noise_sd, 5, items, effect)
        for runs in (5, 10):
            hits = np.mean([compare(d, np.zeros_like(d)).low > 0 for d in
                            (_model(rng, runs, items, run_sd, item_sd, noise_sd, effect) for _ in range(600))])
            assert abs(power(c, runs) - hits) < 0.06, (run_sd, runs, power(c, runs), hits)
        assert power_at_delta(c) == power(c, 5)
        powers = [power(c, r) for r in (3, 5, 10, 20, 40)]
        assert all(x < y for x, y in zip(powers, powers[1:]))  # power rises with runs
        assert power(c, 5, effect=1e-9) <= 0.026  # at most the one-sided error at no effect


def test_power_at_delta():
    from thesislib.stats import power, power_at_delta

    c = compare(np.array([1.0, 2.0, 3.0, 2.5, 1.5]), np.zeros(5), smallest_effect=0.5)
    assert power_at_delta(c) == power(c, 5)
    assert power_at_delta(c) < power(c, 10) < power(c, 20)
    # runs only (one item), nothing to tell apart: the plain noncentral t, 2.5 % at no effect
    assert power(c, 5, effect=1e-9) == pytest.approx(0.025, abs=1e-4)
    assert power_at_delta(c.judged(None, None)) is None  # no δ
    assert power_at_delta(compare(np.ones((1, 4)), np.arange(4.0)[None], single_run="judged",
                                  smallest_effect=0.1)) is None  # one run
    assert power_at_delta(c, items=3) == power(c, 5, items=3)
    unpaired = compare(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.5, 1.0, 0.2]), paired=False, smallest_effect=1.0)
    assert power_at_delta(unpaired) == power(unpaired, 3)


def test_comparisons_written_without_the_interaction_read_as_before():
    old = {"effect": 0.3, "low": 0.1, "high": 0.5, "n": 5, "items": 40, "verdict": "agrees", "method": "jackknife",
           "confidence": 0.95, "smallest_effect": 0.1, "run_variance": 0.004, "item_variance": 0.001}
    c = Comparison.from_dict(old)
    assert c.interaction_variance is None and Comparison.from_dict(c.as_dict()) == c
    assert "interaction_variance" in c.as_dict()
    # the two one-way parts, projected as then: the run part by runs, the item part by items
    from thesislib.stats import _projected_sd

    assert _projected_sd(c, 10, None) == pytest.approx(np.sqrt(0.004 / 2 + 0.001))
    assert _projected_sd(c, 5, 80) == pytest.approx(np.sqrt(0.004 + 0.0005))
    # no parts at all: the whole variance as the runs'
    bare = replace(c, run_variance=None, item_variance=None)
    whole = (0.2 / stats.t.ppf(0.975, 4)) ** 2
    assert _projected_sd(bare, 10, None) == pytest.approx(np.sqrt(whole / 2))
    assert runs_to_decide(bare) < np.inf


def test_run_spread_bounds_are_the_chi_square_interval():
    from thesislib.stats import power, run_spread_bounds

    c = compare(np.array([1.0, 2.0, 3.0, 2.5, 1.5]), np.zeros(5), smallest_effect=0.5)
    low, high = run_spread_bounds(c)
    assert np.isclose(low, 4 / stats.chi2.ppf(0.9, 4)) and np.isclose(high, 4 / stats.chi2.ppf(0.1, 4))
    assert 0.5 < low < 1 < 3.5 < high < 4
    assert power(c, 6, run_scale=high) < power(c, 6) < power(c, 6, run_scale=low)
    assert run_spread_bounds(compare(np.ones((1, 4)), np.zeros((1, 4)), single_run="judged")) is None


# --------------------------------------------------------------------------- 0/1 outcomes

_compare_successes = compare_successes


def test_successes_of_one_run_use_the_exact_sign_test():
    compare_successes = functools.partial(_compare_successes, single_run="judged")  # policies without seeds
    twelve = np.zeros(24)
    twelve[:12] = 1
    assert compare_successes(twelve, np.zeros(24)).verdict == "agrees"
    four = np.zeros(24)
    four[:4] = 1  # 4 of 4 discordant pairs: one-sided p = 1/16
    c = compare_successes(four, np.zeros(24))
    assert c.verdict == "inconclusive" and c.low < 0 < c.high and c.effect == pytest.approx(4 / 24)
    assert sign_test_p(4, 0) == pytest.approx(1 / 16) and sign_test_p(12, 0) == pytest.approx(1 / 4096)
    assert compare_successes(np.zeros(24), twelve).verdict == "differs"
    assert compare_successes(twelve, twelve).verdict == "inconclusive"  # nothing discordant
    # concordant pairs do not count: a success of both arms is no evidence either way
    both = np.ones(24)
    both[12:] = 0
    assert compare_successes(both, both * 0 + (np.arange(24) < 6)).effect == pytest.approx(6 / 24)
    assert _compare_successes(twelve, np.zeros(24)).verdict == "exploratory"  # one trained model: no verdict


def test_successes_of_one_run_are_calibrated_and_cover():
    rng = np.random.default_rng(12)
    agrees = covers = 0
    trials = 2000
    for _ in range(trials):
        p = rng.uniform(0.1, 0.9, 40)  # items differ; both arms alike on each
        a, b = rng.random(40) < p, rng.random(40) < p
        agrees += compare_successes(a.astype(float), b.astype(float), single_run="judged").verdict == "agrees"
        u = rng.random(60)
        d = np.where(u < 0.25, 1, np.where(u < 0.35, -1, 0))
        c = compare_successes((d == 1).astype(float), (d == -1).astype(float))
        covers += c.low <= 0.15 <= c.high
    assert agrees <= 0.025 * trials
    assert covers >= 0.95 * trials


def test_successes_with_clusters_count_clusters():
    # 12 successes in 3 scenes of 4 targets each: 3 discordant clusters, p = 1/8 > 2.5 %
    a = np.zeros(24)
    a[:12] = 1
    clusters = np.repeat(np.arange(6), 4)
    assert compare_successes(a, np.zeros(24), single_run="judged").verdict == "agrees"
    assert compare_successes(a, np.zeros(24), clusters=clusters, single_run="judged").verdict == "inconclusive"
    # clusters of one item test at the same level as no clusters: 6 of 6 decide nothing either way
    six = (np.arange(24) < 6).astype(float)
    alone = compare_successes(six, np.zeros(24), single_run="judged")
    singletons = compare_successes(six, np.zeros(24), clusters=np.arange(24), single_run="judged")
    assert alone.verdict == singletons.verdict == "inconclusive"
    # every cluster alike (no spread for the jackknife): the exact interval of the clusters' signs decides
    many = np.repeat(np.arange(12), 2)
    decided = compare_successes(np.ones(24), np.zeros(24), clusters=many, single_run="judged")
    assert decided.verdict == "agrees" and decided.low > 0 and decided.method.startswith("exact sign test on clusters")
    with pytest.raises(ValueError, match="clusters must have shape"):
        compare_successes(a, np.zeros(24), clusters=clusters[:5])
    with pytest.raises(ValueError, match="0/1 outcomes"):
        compare_successes(a * 0.5, np.zeros(24))


@pytest.mark.parametrize("runs", [3, 5, 10])
def test_successes_of_several_runs_are_calibrated(runs):
    rng = np.random.default_rng(runs)
    agrees = 0
    for _ in range(TRIALS):
        skill = rng.normal(0, 0.5, (runs, 1))  # a seed's skill, the same law for both arms
        base = rng.normal(0, 1, (1, 30))
        p = lambda: 1 / (1 + np.exp(-(base + skill + rng.normal(0, 0.5, (runs, 1)))))
        a, b = (rng.random((runs, 30)) < p()).astype(float), (rng.random((runs, 30)) < p()).astype(float)
        agrees += compare_successes(a, b).verdict == "agrees"
    assert agrees <= 13
    # clusters are resampled whole: the effect is the plain rate difference
    a = (rng.random((runs, 30)) < 0.6).astype(float)
    b = (rng.random((runs, 30)) < 0.4).astype(float)
    c = compare_successes(a, b, clusters=np.repeat(np.arange(10), 3))
    assert c.effect == pytest.approx(a.mean() - b.mean()) and c.items == 10


# --------------------------------------------------------------------------- estimates

def test_an_undefined_leave_one_out_makes_the_interval_unbounded():
    # an AUC-like statistic that is undefined when the one positive item is left out
    values = np.array([0.2, 0.4, 0.9, 0.3])
    stat = lambda runs, items: values[items].mean() if 2 in items else np.nan
    e = estimate(stat, 1, 4)
    assert e.low == -np.inf and e.high == np.inf
    # and one that is defined everywhere keeps a finite interval
    assert np.isfinite(estimate(lambda runs, items: values[items].mean(), 1, 4).low)


def test_estimate_uses_the_runs_degrees_of_freedom():
    from scipy import stats

    x = np.array([[1.0, 2.0], [2.0, 3.0], [3.0, 4.0]])  # 3 runs, 2 items
    e = estimate(lambda r, i: x[np.ix_(r, i)].mean(), 3, 2)
    loo_items = np.array([x[:, 1].mean(), x[:, 0].mean()])
    loo_runs = np.array([x[[1, 2]].mean(), x[[0, 2]].mean(), x[[0, 1]].mean()])
    jack = lambda v: (len(v) - 1) / len(v) * np.sum((v - v.mean()) ** 2)
    half = stats.t.ppf(0.975, 2) * np.sqrt(jack(loo_items) + jack(loo_runs))
    assert e.high == pytest.approx(x.mean() + half)


# --------------------------------------------------------------------------- seeds that misbehave

def test_failed_runs_are_flagged_with_their_reason():
    from thesislib.stats import failed_runs

    scores = [0.5, np.nan, 0.2, np.inf, 0.6]  # validation F1 of five seeds
    assert failed_runs(scores) == {1: "score is NaN", 3: "score is infinite"}
    flagged = failed_runs(scores, trivial=0.3)
    assert list(flagged) == [1, 2, 3] and "worse than the trivial predictor's 0.3" in flagged[2]
    # errors: a run above the trivial predictor's error failed; a tie is no failure
    assert list(failed_runs([1.0, 2.5, 2.0], trivial=2.0, lower_is_better=True)) == [1]
    # one trivial score per run, and per-item scores (a NaN item fails its run; else the mean decides)
    assert list(failed_runs([[0.4, 0.6], [0.1, 0.2], [0.9, np.nan]], trivial=[0.3, 0.1, 0.0])) == [2]
    assert failed_runs([[0.4, 0.6], [0.1, 0.2]], trivial=[0.3, 0.2]) == {
        1: "score 0.15 is worse than the trivial predictor's 0.2"}
    assert failed_runs(np.ones(4), trivial=0.5) == {}
    with pytest.raises(ValueError, match="trivial must be"):
        failed_runs([0.1, 0.2], trivial=np.nan)
    with pytest.raises(ValueError, match="values must have shape"):
        failed_runs(np.zeros((2, 2, 2)))


def test_per_run_differences_score_a_run_as_the_comparison_does():
    from thesislib.stats import per_run_differences

    better, worse = np.array([[1.0, 2.0], [3.0, 4.0], [0.0, 1.0]]), np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    d = per_run_differences(better, worse)
    np.testing.assert_allclose(d, [1.5, 2.5, -0.5])
    assert d.mean() == pytest.approx(compare(better, worse).effect)
    np.testing.assert_allclose(per_run_differences(better, worse, lower_is_better=True), [-1.5, -2.5, 0.5])
    np.testing.assert_allclose(per_run_differences(better, worse, weights=[3, 1]), [1.25, 2.25, -0.75])
    assert per_run_differences(better, worse, weights=[3, 1]).mean() == pytest.approx(
        compare(better, worse, weights=[3, 1]).effect)
    np.testing.assert_allclose(per_run_differences([0.9, 0.8], [0.7, 0.8]), [0.2, 0.0])  # (runs,) scores
    # F1 of summed counts: run 0 finds 2 of 4 with no false positive (F1 2/3) against 1 of 4 (F1 2/5)
    a = np.array([[[1, 0, 1], [1, 0, 1]], [[2, 0, 0], [2, 0, 0]]])
    b = np.array([[[1, 0, 1], [0, 0, 2]], [[1, 1, 1], [2, 0, 0]]])
    f = per_run_differences(a, b, score="f1")
    np.testing.assert_allclose(f, [2 / 3 - 2 / 5, 1 - 6 / 8])
    assert f.mean() == pytest.approx(compare_f1(a, b).effect)
    variants = np.stack([a, b], axis=2)  # two variants per run
    np.testing.assert_allclose(per_run_differences(variants, variants[:, :, ::-1], score="f1"), [0, 0], atol=1e-12)
    with pytest.raises(ValueError, match="paired arms need as many runs"):
        per_run_differences(better, worse[:2])
    with pytest.raises(ValueError, match="score must be one of"):
        per_run_differences(better, worse, score="auc")


def test_the_exact_sign_flip_test_over_seeds():
    import itertools

    from thesislib.stats import sign_flip_p

    # by hand: the 8 sums ±1 ±2 ±3 are 6, 4, 2, 0, 0, −2, −4, −6; observed 1 − 2 + 3 = 2
    assert sign_flip_p([1.0, -2.0, 3.0]) == pytest.approx(3 / 8)
    assert sign_flip_p([1.0, -2.0, 3.0], "less") == pytest.approx(6 / 8)
    assert sign_flip_p([1.0, -2.0, 3.0], "two-sided") == pytest.approx(6 / 8)
    # the smallest attainable one-sided p is 2^-n: 1/32 at 5 seeds, above 2.5 %; 1/64 at 6
    assert sign_flip_p(np.full(5, 0.3)) == pytest.approx(1 / 32)
    assert sign_flip_p(np.full(6, 0.3)) == pytest.approx(1 / 64)
    assert sign_flip_p(np.full(5, 0.3), "two-sided") == pytest.approx(2 / 32)
    # against brute force on random differences
    d = np.random.default_rng(0).normal(0.4, 1.0, 9)
    sums = np.array([np.dot(s, np.abs(d)) for s in itertools.product([1, -1], repeat=9)])
    assert sign_flip_p(d) == pytest.approx(np.mean(sums >= d.sum() - 1e-12))
    assert sign_flip_p(d, "two-sided") == pytest.approx(np.mean(np.abs(sums) >= abs(d.sum()) - 1e-12))
    # beyond 20 differences: random assignments, a valid p near the exact one
    many = np.full(24, 1.0)
    assert sign_flip_p(many, draws=2000) == pytest.approx(1 / 2001)
    with pytest.raises(ValueError, match="alternative must be one of"):
        sign_flip_p(d, "both")
    with pytest.raises(ValueError, match="finite"):
        sign_flip_p([0.1, np.nan])


def test_seeds_agree_compares_the_sign_flip_test_with_the_interval():
    from thesislib.stats import seeds_agree

    steady = np.array([0.5, 0.6, 0.55, 0.7, 0.45, 0.65])  # six seeds, every one better: both exclude 0
    c = compare(steady, np.zeros(6))
    assert c.low > 0 and seeds_agree(c, steady) is True
    mixed = np.array([0.4, -0.3, 0.2, -0.1, 0.3, -0.2])  # neither excludes 0
    assert seeds_agree(compare(mixed, np.zeros(6)), mixed) is True
    # five seeds gain 1 and one loses 0.1: the t interval excludes 0, the sign-flip test (p = 2/64) does not
    one_loss = np.array([1.0, 1.0, 1.0, 1.0, 1.0, -0.1])
    c = compare(one_loss, np.zeros(6))
    assert c.low > 0 and seeds_agree(c, one_loss) is False
    # one outlying seed: the interval holds 0, while all six signs agree (p = 1/64)
    outlier = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 10.0])
    c = compare(outlier, np.zeros(6))
    assert c.low < 0 < c.high and seeds_agree(c, outlier) is False
    # fewer than six seeds, unpaired, or differences of other runs: nothing to say
    assert seeds_agree(compare(steady[:5], np.zeros(5)), steady[:5]) is None
    assert seeds_agree(compare(steady, np.zeros(6), paired=False), steady) is None
    assert seeds_agree(compare(steady, np.zeros(6)), steady[:5]) is None


# compare_percentile: Figure 4.8's reading, a percentile over runs, by bootstrap

def test_percentile_effect_is_the_difference_of_the_runs_percentiles_in_the_claims_direction():
    rng = np.random.default_rng(0)
    worse = 10 + rng.normal(0, 1, (8, 30))
    better = worse - 2 + rng.normal(0, 0.1, (8, 30))
    c = compare_percentile(better, worse, 20, lower_is_better=True, smallest_effect=1.0, min_runs=8)
    expected = np.percentile(worse.mean(1), 20) - np.percentile(better.mean(1), 20)
    assert c.effect == pytest.approx(expected) and c.low < c.effect < c.high and c.low > 1.0
    assert c.verdict == "agrees" and c.method == "bootstrap" and (c.n, c.items) == (8, 30)
    flipped = compare_percentile(worse, better, 20, lower_is_better=True, smallest_effect=1.0, min_runs=8)
    assert flipped.effect == pytest.approx(-expected) and flipped.verdict == "differs"
    higher = compare_percentile(-better, -worse, 80, smallest_effect=1.0)  # scores, higher is better: the same runs
    assert higher.effect == pytest.approx(expected)
    assert higher.verdict == "exploratory"  # 8 runs, below min_runs: its numbers, no verdict


def test_percentile_same_seed_gives_the_same_interval_and_one_run_none():
    rng = np.random.default_rng(1)
    a, b = rng.normal(0, 1, (5, 10)), rng.normal(0, 1, (5, 10))
    assert compare_percentile(a, b, 20) == compare_percentile(a, b, 20)
    one = compare_percentile(a[:1], b[:1], 20)
    assert one.low == -np.inf and one.high == np.inf and one.verdict == "exploratory"


def test_percentile_bad_input_is_refused_by_name():
    a = np.zeros((3, 4))
    with pytest.raises(ValueError, match="q"):
        compare_percentile(a, a, 120)
    with pytest.raises(ValueError, match="same shape"):
        compare_percentile(a, np.zeros((3, 5)), 20)
    with pytest.raises(ValueError, match="finite"):
        compare_percentile(a + np.nan, a, 20)
