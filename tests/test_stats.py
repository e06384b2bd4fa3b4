"""thesislib.stats: calibration on simulated data with run and item effects, orientation, pairing,
and the F1 route against summed counts."""

import functools

from dataclasses import replace

from scipy import stats

import numpy as np
import pytest

from thesislib.stats import (VERDICTS, Comparison, compare, compare_f1, compare_successes, estimate, f1_from_counts,
                             family_confidence, runs_to_decide, sign_test_p, verdict)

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
    """compare() records the jackknife's two parts; more runs shrink only the run part, more items
    only the item part, so a spread that lies in the test items is not cured by runs."""
    from thesislib.stats import power

    rng = np.random.default_rng(1)
    item_effects = rng.normal(0, 1.0, size=40)  # the items differ a lot, the runs hardly
    better = 0.3 + item_effects + rng.normal(0, 0.01, size=(5, 40))
    worse = np.zeros((5, 40)) + rng.normal(0, 0.01, size=(5, 40))
    c = compare(better, worse, smallest_effect=0.2)
    assert c.item_variance > 100 * c.run_variance > 0
    assert np.isclose(c.run_variance + c.item_variance,
                      ((c.high - c.low) / 2 / stats.t.ppf(0.975, 4)) ** 2)
    assert Comparison.from_dict(c.as_dict()) == c
    assert runs_to_decide(c) == 10_000  # the items' part alone keeps the interval wider than δ
    assert runs_to_decide(c, items=4000) < 50  # a hundred times the items decides it
    assert power(c, 10, items=400) > power(c, 10) > 0
    assert abs(power(c, 50) - power(c, 10)) < 0.05  # runs hardly help here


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
