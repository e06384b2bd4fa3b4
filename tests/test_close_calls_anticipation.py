"""Notebook 08's one event rule, onset anticipation, the learned predictor and the location
measures (thesislib.traffic.safety, .anticipation, .location), against hand-made cases."""

import numpy as np
import pytest

from thesislib.stats import Comparison
from thesislib.traffic.close_calls.anticipation import (FEATURES, compare_pooled, fit_logistic, logistic_scores, merge,
                                                        onset_candidates, pooled, ttc_then_distance)
from thesislib.traffic.close_calls.pipeline import average_precision, match_events, series_events
from thesislib.traffic.close_calls.location import agreement_over_exposure, error_at_closest_approach
from thesislib.traffic.safety import EVENT_RULE, EventRule, extract_events

T = np.round(np.arange(0, 10.0, 0.1), 10)  # 10 frames a second


def _dip_and_return():
    """A TTC series with one close call that dips below 1.5 s, rises to 1.6 s for 0.3 s and dips again."""
    ttc = np.full(len(T), 5.0)
    ttc[30:45] = 1.0
    ttc[45:48] = 1.6
    ttc[48:60] = 1.0
    return ttc


def test_one_close_call_that_dips_and_returns_is_one_event_on_both_sides():
    ttc = _dip_and_return()
    truth_cut = EVENT_RULE.events(ttc, T, 1.5)
    assert len(truth_cut) == 1 and truth_cut[0][:2] == pytest.approx((3.0, 5.9))
    # the old truth's cut (no hysteresis) made two fragments, one of which an estimate spanning both missed
    assert len(extract_events(ttc, T, 1.5, 1.5, 0.2)) == 2
    # the estimate, cut by the same rule, matches it one to one: even an oracle no longer pays
    estimated = series_events([{"tracks": (0, 1), "frames": np.arange(len(T)), "ttc": ttc, "xy": None}], T, 1.5)
    truth = [{"a": 4, "b": 9, "start": s, "end": e, "t_min": m} for s, e, m in truth_cut]
    assert match_events(estimated, truth, np.array([4, 9]))[:3] == (1, 0, 0)
    # a short gap in the samples is bridged alike
    gappy = ttc.copy()
    gappy[40:43] = np.nan
    assert len(EVENT_RULE.events(gappy, T, 1.5)) == 1
    with pytest.raises(ValueError, match="hysteresis must be a number >= 1"):
        EventRule(hysteresis=0.5)


def _series(ttc, tracks=(0, 1), d=None):
    frames = np.arange(len(T))
    return {"tracks": tracks, "frames": frames, "ttc": ttc, "d": np.linspace(20, 2, len(T)) if d is None else d,
            "xy": np.column_stack([T, np.zeros(len(T))])}


def test_onset_candidates_leave_out_events_under_way():
    truth = [{"a": 4, "b": 9, "start": 5.0, "end": 6.0}]
    ttc = np.full(len(T), 8.0)
    ttc[:10] = np.nan  # no TTC yet: the lowest score
    c = onset_candidates([_series(ttc)], truth, np.array([4, 9]), T, 1.0, features=True)
    t0 = T[c["key"][:, 2]]
    # no candidate inside the event, none whose t0 + 1 s leaves the sequence
    assert not np.any((t0 >= 5.0 - 1e-9) & (t0 <= 6.0 + 1e-9)) and t0.max() == pytest.approx(8.9)
    # positives: t0 in [4.0, 5.0), an onset within the lead
    assert np.allclose(np.sort(t0[c["labels"]]), np.round(np.arange(4.0, 5.0, 0.1), 10))
    assert (~c["defined"]).sum() == 10 and np.all(c["scores"][~c["defined"]] < c["scores"][c["defined"]].min())
    # the lowest score is one constant, below every finite TTC of every sequence (pooled across them)
    far = onset_candidates([_series(np.full(len(T), 1e4))], truth, np.array([4, 9]), T, 1.0)
    assert c["scores"][~c["defined"]].max() < far["scores"].min()
    # a short close call that starts and ends within the lead is an onset too
    short = [{"a": 4, "b": 9, "start": 5.0, "end": 5.2}]
    s2 = onset_candidates([_series(np.full(len(T), 8.0))], short, np.array([4, 9]), T, 1.0)
    t2 = T[s2["key"][:, 2]]
    assert np.allclose(np.sort(t2[s2["labels"]]), np.round(np.arange(4.0, 5.0, 0.1), 10))
    # the TTC-then-distance rule orders the no-TTC candidates by distance, still below every finite TTC
    ranked = ttc_then_distance(c)
    low = ranked["scores"][~c["defined"]]
    assert np.all(np.diff(low) > 0) and low.max() < ranked["scores"][c["defined"]].min()
    assert c["features"].shape == (len(t0), len(FEATURES)) and np.all(np.isfinite(c["features"]))
    # another estimator of the same tracks has the same candidates
    other = onset_candidates([_series(np.full(len(T), 3.0))], truth, np.array([4, 9]), T, 1.0)
    assert np.array_equal(other["key"], c["key"]) and np.array_equal(other["labels"], c["labels"])
    with pytest.raises(ValueError, match="lead_s must be a positive number"):
        onset_candidates([], truth, np.array([4, 9]), T, 0.0)


def test_logistic_regression_recovers_a_known_direction():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4000, 3))
    y = rng.random(4000) < 1 / (1 + np.exp(-(2.0 * x[:, 0] - 1.0 * x[:, 2] - 1.0)))
    model = fit_logistic(x, y, l2=0.0)
    w = model["weights"] / model["scale"]
    assert w[0] == pytest.approx(2.0, abs=0.25) and w[2] == pytest.approx(-1.0, abs=0.2) and abs(w[1]) < 0.2
    assert np.array_equal(fit_logistic(x, y)["weights"], fit_logistic(x, y)["weights"])  # deterministic
    flat = fit_logistic(x, np.zeros(4000))
    assert np.all(flat["weights"] == 0) and np.all(logistic_scores(flat, x) < -5)


def test_pooled_average_precision_and_its_paired_comparison():
    perfect = {"scores": np.array([3.0, 2.0, 1.0, 0.0]), "labels": np.array([True, False, False, False])}
    blind = {"scores": np.array([0.0, 2.0, 1.0, 3.0]), "labels": np.array([True, False, False, False])}
    arm = lambda c: [[c, c], [c, c], [c, c]]  # 3 runs of 2 sequences
    assert pooled(arm(perfect), average_precision)([0, 1, 2], [0, 1]) == pytest.approx(1.0)
    c = compare_pooled(arm(perfect), arm(blind), average_precision, smallest_effect=0.05)
    assert isinstance(c, Comparison) and c.effect == pytest.approx(1.0 - 0.25) and c.n == 3
    assert compare_pooled(arm(perfect)[:1], arm(blind)[:1], average_precision).verdict == "exploratory"
    with pytest.raises(ValueError, match="same runs and sequences"):
        compare_pooled(arm(perfect), arm(blind)[:2], average_precision)
    ratio = compare_pooled(arm(perfect), arm(blind), average_precision, scale="log_ratio", smallest_effect=np.log(1.25))
    assert ratio.effect == pytest.approx(np.log(1.0 / 0.25))  # four times the AP: ln 4, whatever the base rate
    with pytest.raises(ValueError, match="scale must be one of"):
        compare_pooled(arm(perfect), arm(blind), average_precision, scale="ratio")


def test_agreement_over_exposure_credits_only_what_exposure_does_not_explain():
    extent = (0.0, 50.0, 0.0, 50.0)
    rng = np.random.default_rng(1)
    exposure = np.concatenate([rng.normal([10, 10], 3, (400, 2)), rng.normal([40, 40], 3, (400, 2))])
    truth = rng.normal([40, 40], 2, (30, 2))  # close calls at one of the two busy places only
    good = agreement_over_exposure(truth + 0.5, truth, exposure, extent)
    busy = agreement_over_exposure(exposure[::20], truth, exposure, extent)  # events wherever traffic is
    assert good["agreement"] > 0.9 and good["excess"] > 0.3
    assert busy["excess"] == pytest.approx(busy["agreement"] - busy["exposure_agreement"]) and busy["excess"] < 0.2
    assert np.isnan(agreement_over_exposure([], truth, [], extent)["agreement"])


def test_location_error_is_taken_at_the_true_closest_approach():
    s = _series(np.full(len(T), 1.0))  # the pair's estimated midpoint moves along x at 1 m/s
    events = [{"tracks": (0, 1), "t_min": 2.0}]  # the estimate's own minimum, a second early
    truth = [{"t_min": 3.0, "xy": [3.5, 0.0]}]
    assert error_at_closest_approach([s], events, [(0, 0)], truth, T) == pytest.approx([0.5])
    no_place = {**s, "xy": None}
    assert error_at_closest_approach([no_place], events, [(0, 0)], truth, T) == []


def test_pooled_scores_from_one_sort_equal_those_of_each_subset():
    """The jackknife's subsets are masks of one sorted order: the same AP and AUC, ties included,
    as sorting each subset (close_calls.average_precision and roc_auc)."""
    from thesislib.traffic.close_calls.pipeline import roc_auc

    rng = np.random.default_rng(3)
    runs = [[{"scores": rng.integers(0, 6, n).astype(float), "labels": rng.random(n) < 0.2} for n in (40,) * 6 + (0,)]
            for _ in range(3)]
    runs[1][2] = {"scores": rng.normal(size=30), "labels": np.zeros(30, bool)}  # a sequence without positives
    for measure in (average_precision, roc_auc):
        fast = pooled(runs, measure)
        for items in ([0, 1, 2, 3, 4, 5, 6], [1, 3, 6], [2], [6], [2, 6]):
            for r in range(3):
                scores = np.concatenate([runs[r][i]["scores"] for i in items])
                labels = np.concatenate([runs[r][i]["labels"] for i in items])
                assert fast([r], items) == pytest.approx(measure(scores, labels), nan_ok=True)


def test_candidates_of_several_series_are_those_of_each_series_stacked():
    """One call over a sequence's series gives each series' candidates and features in turn."""
    rng = np.random.default_rng(5)
    series = []
    for k in range(6):
        frames = np.sort(rng.choice(len(T), size=rng.integers(2, 60), replace=False))
        ttc = np.where(rng.random(len(frames)) < 0.3, np.inf, rng.uniform(0.2, 6.0, len(frames)))
        ttc[rng.random(len(frames)) < 0.1] = np.nan
        series.append({"tracks": (k, k + 1), "frames": frames, "ttc": ttc, "d": rng.uniform(1, 30, len(frames)),
                       "xy": None})
    vehicles = np.arange(8)
    truth = [{"a": 1, "b": 2, "start": 2.0, "end": 3.5}, {"a": 4, "b": 5, "start": 6.0, "end": 6.4}]
    for lead in (0.5, 1.0, 2.0):
        whole = onset_candidates(series, truth, vehicles, T, lead, features=True)
        parts = [onset_candidates([s], truth, vehicles, T, lead, features=True) for s in series]
        stacked = merge(parts)  # every field stacked, each set's ``previous`` moved by the rows before it
        for key in whole:
            assert np.allclose(whole[key], stacked[key]), key
            if key != "previous":
                assert np.allclose(whole[key], np.concatenate([p[key] for p in parts])), key
        assert whole["labels"].any() and (whole["previous"] >= 0).any()


def test_pair_series_of_a_sequence_are_those_of_each_track_pair_alone():
    from thesislib.traffic.close_calls.pipeline import frame_pairs, pair_series

    rng = np.random.default_rng(6)
    times = T[:40]
    # four vehicles: 0 and 1 drive at each other along x, 2 and 3 stand far away
    where = lambda v: np.stack([np.array([5.0 * times, 30.0 - 5.0 * times, 0 * times + 80, 0 * times - 80])[v],
                                np.zeros_like(times) + 0.5 * v], -1)

    def sequence(swapped):
        order = np.tile([0, 1, 2, 3], (40, 1))
        order[swapped] = [1, 0, 3, 2]  # the boxes of a frame listed in another order
        frames, track = np.repeat(np.arange(40), 4), order.ravel()
        pairs = frame_pairs(frames)
        xy = np.stack([np.array([where(v)[f] for v, f in zip(track[pairs[:, k]], frames[pairs[:, k]])])
                       for k in (0, 1)], 1)
        d = np.linalg.norm(xy[:, 0] - xy[:, 1], axis=1)
        return {"frame": frames}, {"pairs": pairs, "track": track}, d, xy

    det, seen, d, xy = sequence(rng.random(40) < 0.4)
    whole = pair_series(det, seen, d, xy, times)
    low, high = np.minimum(*seen["track"][seen["pairs"]].T), np.maximum(*seen["track"][seen["pairs"]].T)
    for s in whole:
        rows = np.flatnonzero((low == s["tracks"][0]) & (high == s["tracks"][1]))
        alone = pair_series(det, {**seen, "pairs": seen["pairs"][rows]}, d[rows], xy[rows], times)
        assert len(alone) == 1 and np.array_equal(alone[0]["frames"], s["frames"])
        assert np.allclose(alone[0]["ttc"], s["ttc"], equal_nan=True) and np.allclose(alone[0]["xy"], s["xy"])
    # each vehicle's line follows its track, whichever order its box had in the frame: swapped boxes
    # give the TTC of boxes never swapped (0 and 1 close at 10 m/s from 30 m apart, 0.5 m to the side)
    steady = {tuple(s["tracks"]): s for s in pair_series(*sequence(np.zeros(40, bool)), times)}
    for s in whole:
        assert np.allclose(s["ttc"], steady[tuple(s["tracks"])]["ttc"], equal_nan=True)
    head_on = next(s for s in whole if s["tracks"] == (0, 1))
    dx = 30.0 - 10.0 * times[5:25]  # until they are 5 m apart
    assert np.allclose(head_on["ttc"][5:25], (dx ** 2 + 0.25) / (10.0 * dx), rtol=1e-3)


def test_compare_pooled_records_the_three_parts_of_its_variance():
    """compare_pooled's AP comparison keeps its interval and records the run, sequence and
    run x sequence parts (delete-one-run, delete-one-sequence, delete-both jackknifes), finite and not
    negative, from which power and runs_to_decide project; for a score that is a plain mean the parts
    are compare()'s."""
    from thesislib.stats import NEVER, compare, estimate, power, power_at_delta, runs_to_decide

    rng = np.random.default_rng(7)
    labels = [rng.random(60) < 0.2 for _ in range(6)]  # 6 sequences, the same candidates for both estimators

    def arm(skill):
        return [[{"scores": rng.normal(size=60) + (skill + rng.normal(0, 0.5)) * l, "labels": l} for l in labels]
                for _ in range(4)]
    better, worse = arm(1.5), arm(0.5)
    c = compare_pooled(better, worse, average_precision, smallest_effect=0.05)
    parts = (c.run_variance, c.item_variance, c.interaction_variance)
    assert all(p is not None and np.isfinite(p) and p >= 0 for p in parts) and c.interaction_variance > 0
    statistic = lambda r, i: pooled(better, average_precision)(r, i) - pooled(worse, average_precision)(r, i)
    plain = estimate(statistic, 4, 6)  # the interval is the one it always was
    assert (c.low, c.high) == pytest.approx((plain.low, plain.high))
    assert Comparison.from_dict(c.as_dict()) == c
    assert 0 < power_at_delta(c) <= 1 and power(c, 8) > power(c, 4)
    assert runs_to_decide(c) == NEVER or runs_to_decide(c) >= 2
    ratio = compare_pooled(better, worse, average_precision, scale="log_ratio", smallest_effect=np.log(1.25))
    assert all(np.isfinite(p) for p in (ratio.run_variance, ratio.item_variance, ratio.interaction_variance))
    # a measure that is a plain mean of the candidates' scores: the same parts as compare() of the per-sequence
    # means when every sequence has as many candidates
    mean_score = lambda scores, labels: float(np.mean(scores))
    m = compare_pooled(better, worse, mean_score)
    per_item = lambda a: np.array([[np.mean(seq["scores"]) for seq in run] for run in a])
    direct = compare(per_item(better), per_item(worse))
    assert (m.run_variance, m.item_variance, m.interaction_variance) == pytest.approx(
        (direct.run_variance, direct.item_variance, direct.interaction_variance))
    # one run: exploratory, no run x sequence part to tell apart
    single = compare_pooled(better[:1], worse[:1], average_precision)
    assert single.verdict == "exploratory" and single.interaction_variance in (0.0, None)


def test_compare_pooled_stores_each_runs_difference():
    rng = np.random.default_rng(3)
    arm = lambda noise: [[{"scores": rng.normal(0, noise, 6) + np.arange(6)[::-1] * (noise < 1),
                           "labels": np.arange(6) < 2} for _ in range(4)] for _ in range(3)]
    c = compare_pooled(arm(0.5), arm(1.5), average_precision)
    assert c.run_differences is not None and len(c.run_differences) == 3
    assert np.mean(c.run_differences) == pytest.approx(c.effect)
