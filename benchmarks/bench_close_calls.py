"""Notebook 08's pipeline, each vectorised step against the path it replaced, side by side in one run.

The old paths are kept here as benchmark arms (the library has only the new ones), and every pair is
checked for the same numbers before it is timed:

- **causal lines**: every track pair's least-squares line through its last 0.5 s, one series at a time
  with running sums (old) against one call for all series of a sequence, lag by lag
  (``thesislib.traffic.safety.causal_line`` with ``groups``);
- **events**: the event rule sample by sample for each series (old) against segments of all series
  at once (``thesislib.traffic.safety.grouped_events``), at the 16 thresholds of the validation grid;
- **pooled AP jackknife**: each subset a mask of one sorted order (old) against sums of per-sequence
  counts (``thesislib.traffic.close_calls.anticipation.pooled``), for the leave-one-out subsets of a jackknife;
- **path positions**: ``Path.at`` vehicle by vehicle (old) against ``PathTable.at`` for all at once, the
  inner step of ``simulate_traffic``;
- **frame pairs**: a loop over frames (old) against ``frame_pairs``' ragged ranges.

Inputs are simulated here (one 60 s sequence of the ``book`` traffic, noisy boxes, tracks), so the
script needs no data folder. Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_close_calls.py [repeats]``.
"""

import sys
import time

import numpy as np

from thesislib.traffic import intersection_camera
from thesislib.traffic.close_calls.anticipation import onset_candidates, pooled
from thesislib.traffic.close_calls.pipeline import average_precision, estimated_series, frame_pairs, observed
from thesislib.traffic.sim.movements import PathTable, make_paths, simulate_traffic
from thesislib.traffic.safety import EVENT_RULE, causal_line, ground_homography
from thesislib.traffic.sim.sequences import observe, pair_truth, true_events


def old_causal_line(values, times, window_s):
    """The replaced version: running sums over one series."""
    d, t = np.asarray(values, float), np.asarray(times, float)
    ok = ~np.isnan(d)
    ti, di = t[ok], d[ok]
    smoothed, rate = np.full(len(d), np.nan), np.full(len(d), np.nan)
    if len(ti) >= 2:
        c = lambda x: np.concatenate([[0.0], np.cumsum(x)])
        s1, st, sd, stt, std = c(np.ones_like(ti)), c(ti), c(di), c(ti * ti), c(ti * di)
        end = np.arange(1, len(ti) + 1)
        begin = np.searchsorted(ti, ti - window_s - 1e-9, side="left")
        n = s1[end] - s1[begin]
        mt, md = (st[end] - st[begin]) / n, (sd[end] - sd[begin]) / n
        var = (stt[end] - stt[begin]) / n - mt ** 2
        cov = (std[end] - std[begin]) / n - mt * md
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = np.where((n >= 2) & (var > 1e-12), cov / var, np.nan)
        smoothed[ok], rate[ok] = np.where(np.isnan(slope), np.nan, md + slope * (ti - mt)), slope
    return smoothed, rate


def old_events(values, times, on, off, min_duration_s, max_gap_s):
    """The replaced version: the event rule one sample at a time."""
    events, start, last, low_t, low_v = [], None, None, None, np.inf

    def close():
        if start is not None and last - start >= min_duration_s - 1e-9:
            events.append((float(start), float(last), float(low_t)))

    for t, v in zip(times, values):
        if np.isnan(v):
            if start is not None and t - last > max_gap_s + 1e-9:
                close()
                start = None
            continue
        if start is None:
            if v < on:
                start, last, low_t, low_v = t, t, t, v
        elif v > off:
            close()
            start = None
        else:
            last = t
            if v < low_v:
                low_t, low_v = t, v
    close()
    return events


def old_pooled_ap(candidates):
    """The replaced version: one sort per run, each subset a mask of it."""
    orders = []
    for run in candidates:
        scores = np.concatenate([c["scores"] for c in run])
        order = np.argsort(-scores, kind="stable")
        item = np.concatenate([np.full(len(c["scores"]), i) for i, c in enumerate(run)])[order]
        labels = np.concatenate([c["labels"] for c in run])[order]
        orders.append((scores[order], labels, item, len(run)))

    def statistic(runs, items):
        values = []
        for r in runs:
            s, labels, item, n = orders[r]
            keep = np.zeros(n, bool)
            keep[np.asarray(items)] = True
            mask = keep[item]
            values.append(average_precision(s[mask], labels[mask]))
        return float(np.mean(values))
    return statistic


def old_frame_pairs(frames):
    out = []
    for f in np.unique(frames):
        idx = np.flatnonzero(frames == f)
        a, b = np.triu_indices(len(idx), 1)
        out.append(np.column_stack([idx[a], idx[b]]))
    return np.concatenate(out).astype(np.int64) if out else np.zeros((0, 2), np.int64)


def best_of(repeats, call):
    """The smallest of ``repeats`` wall times of ``call()``, and its last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return min(times), result


def main(repeats: int = 3) -> dict:
    camera = intersection_camera()
    traffic = simulate_traffic(1, seconds=60.0, flow_per_lane_h=300.0, risky_rate=0.3)
    det = observe(traffic, camera)
    seen = observed(det, 0.2, np.random.default_rng(0))
    series, vehicles = estimated_series(det, seen, traffic.times, "homography", homography=ground_homography(camera))
    truth = true_events(traffic, pair_truth(traffic), camera)
    rows = {}

    # causal lines of every series of the sequence
    t_of = [traffic.times[s["frames"]] for s in series]
    old_t, old = best_of(repeats, lambda: [old_causal_line(s["d"], t, 0.5) for s, t in zip(series, t_of)])
    group = np.repeat(np.arange(len(series)), [len(s["d"]) for s in series])
    d_all, t_all = np.concatenate([s["d"] for s in series]), np.concatenate(t_of)
    new_t, new = best_of(repeats, lambda: causal_line(d_all, t_all, 0.5, group))
    assert np.allclose(np.concatenate([o[0] for o in old]), new[0], atol=1e-6, equal_nan=True)
    rows["causal lines, one sequence"] = (old_t, new_t)

    # events of every series at the 16 thresholds of the grid
    ttc_all = np.concatenate([s["ttc"] for s in series])
    grid = np.arange(0.25, 4.01, 0.25)
    rule = EVENT_RULE
    old_t, old = best_of(repeats, lambda: [[e for s, t in zip(series, t_of) for e in old_events(
        s["ttc"], t, x, rule.hysteresis * x, rule.min_duration_s, rule.max_gap_s)] for x in grid])
    new_t, new = best_of(repeats, lambda: [rule.grouped(ttc_all, t_all, group, x) for x in grid])
    assert [len(o) for o in old] == [len(n["start"]) for n in new]
    assert all(np.allclose([e[0] for e in o], n["start"]) for o, n in zip(old, new))
    rows["events at 16 thresholds"] = (old_t, new_t)

    # the pooled AP of a jackknife: 5 runs of 20 sequences (the one sequence's candidates, reshuffled)
    base = onset_candidates(series, truth, vehicles, traffic.times, 1.0)
    rng = np.random.default_rng(1)
    runs = [[{"scores": base["scores"] + rng.normal(0, 0.1, len(base["scores"])), "labels": base["labels"]}
             for _ in range(20)] for _ in range(5)]
    subsets = [[i for i in range(20) if i != k] for k in range(20)]
    jackknife = lambda statistic: [statistic(range(5), items) for items in subsets]
    old_t, old = best_of(repeats, lambda: jackknife(old_pooled_ap(runs)))
    new_t, new = best_of(repeats, lambda: jackknife(pooled(runs, average_precision)))
    assert np.allclose(old, new, equal_nan=True)
    rows["pooled AP, 20 leave-one-out subsets"] = (old_t, new_t)

    # path positions of 20 vehicles, 900 steps (one sequence's simulation)
    paths = make_paths()
    table = PathTable(paths)
    which, s = rng.integers(0, len(paths), 20), rng.uniform(0, 100, 20)
    old_t, old = best_of(repeats, lambda: [[paths[p].at(x) for p, x in zip(which, s)] for _ in range(900)][-1])
    new_t, new = best_of(repeats, lambda: [table.at(which, s) for _ in range(900)][-1])
    assert np.allclose(np.array([o[0] for o in old]), new[0], atol=1e-9)
    rows["path positions, 900 steps of 20 vehicles"] = (old_t, new_t)

    old_t, old = best_of(repeats, lambda: old_frame_pairs(det["frame"]))
    new_t, new = best_of(repeats, lambda: frame_pairs(det["frame"]))
    assert np.array_equal(old, new)
    rows["frame pairs, one sequence"] = (old_t, new_t)

    print(f"notebook 08's pipeline, old path against new (best of {repeats}; same numbers checked first)")
    print(f"{'step':<44}{'old':>10}{'new':>10}{'ratio':>8}")
    for name, (a, b) in rows.items():
        print(f"{name:<44}{1e3 * a:>8.1f}ms{1e3 * b:>8.1f}ms{a / b:>7.1f}x")
    return {name: a / b for name, (a, b) in rows.items()}


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
