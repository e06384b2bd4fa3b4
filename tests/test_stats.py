"""thesislib.stats: calibration on simulated data with run and item effects, orientation, pairing,
and the F1 route against summed counts."""

import numpy as np
import pytest

from thesislib.stats import compare, compare_f1, f1_from_counts

TRIALS = 400


def hierarchical(rng, runs, items, effect=0.0, run_sd=1.0, item_sd=0.5, noise_sd=1.0, shared_run_sd=0.0):
    """Two arms on the same items: a per-run effect of each arm (and one shared by both arms of a
    seed), an item-by-arm effect and noise; the true effect of the first arm is ``effect``."""
    shared = rng.normal(0, shared_run_sd, (runs, 1))
    base = rng.normal(0, 1.0, (1, items)) + shared
    a = base + effect + rng.normal(0, run_sd, (runs, 1)) + rng.normal(0, item_sd, (1, items)) + rng.normal(0, noise_sd, (runs, items))
    b = base + rng.normal(0, run_sd, (runs, 1)) + rng.normal(0, noise_sd, (runs, items))
    return a, b


@pytest.mark.parametrize("runs", [3, 5])
def test_false_agrees_on_null_data_is_at_most_nominal(runs):
    rng = np.random.default_rng(runs)
    agrees = sum(compare(*hierarchical(rng, runs, 30)).verdict == "agrees" for _ in range(TRIALS))
    # nominal one-sided rate 2.5 %: 10 of 400 (binomial sd about 3); the default measured about
    # 1.5 % here and Welch-Satterthwaite's degrees of freedom about 3.5 %, which this bound refuses
    assert agrees <= 13, f"{agrees} of {TRIALS} null comparisons said agrees"


@pytest.mark.parametrize("runs,items", [(3, 30), (5, 30), (10, 1), (4, 200)])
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
    # one source of variance only: items (runs identical); the interval must still cover
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(TRIALS):
        d = rng.normal(0.2, 1.0, 60)
        c = compare(np.tile(d, (3, 1)), np.zeros((3, 60)))
        hits += c.low <= 0.2 <= c.high
    assert 0.92 * TRIALS <= hits <= 0.99 * TRIALS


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


def test_a_single_run_is_never_a_verdict():
    c = compare(np.array([[0.9, 0.8, 0.95]]), np.array([[0.1, 0.2, 0.1]]))
    assert c.verdict == "inconclusive" and c.low == -np.inf and c.high == np.inf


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
    with pytest.raises(ValueError, match="dof must be one of min, satterthwaite"):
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
