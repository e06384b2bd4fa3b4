"""Safety measures, events, tracks and the close-call pipeline of notebook 08, against known answers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as scipy_stats

from thesislib.stats import estimate
from thesislib.traffic.close_calls.pipeline import average_precision, frame_pairs, match_events, roc_auc
from thesislib.traffic.sim.movements import PathTable, conflict_matrix, make_paths, simulate_traffic
from thesislib.traffic.safety import (causal_line, extract_events, ground_gaps, grouped_events, ground_homography, pixels_to_ground,
                                      post_encroachment_time, time_to_collision, ttc_from_distance, vehicle_ttc)
from thesislib.traffic.sim.scene import intersection_camera
from thesislib.traffic.sim.separation import closest_distances
from thesislib.traffic.close_calls.tracking import track_boxes


def test_ttc_head_on_crossing_following_diverging():
    assert time_to_collision([0, 0], [10, 0], [100, 0], [-10, 0], 2.0) == pytest.approx(98 / 20)
    # perpendicular paths reaching the origin together: centres sqrt(2) |10 - 10 t| apart
    assert time_to_collision([-10, 0], [10, 0], [0, -10], [0, 10], 1.0) == pytest.approx(1 - 1 / (10 * np.sqrt(2)))
    assert time_to_collision([0, 0], [15, 0], [20, 0], [10, 0], 4.0) == pytest.approx(16 / 5)
    assert time_to_collision([0, 0], [-5, 0], [20, 0], [10, 0], 4.0) == np.inf  # diverging
    assert time_to_collision([0, 0], [10, 0], [20, 0], [10, 0], 4.0) == np.inf  # following at the same speed
    assert time_to_collision([0, 0], [10, 0], [50, 5], [-10, 0], 2.0) == np.inf  # passing 5 m apart
    assert time_to_collision([0, 0], [0, 0], [1, 0], [0, 0], 2.0) == 0.0  # already touching


def test_ttc_broadcasts_and_rejects_bad_input():
    t = time_to_collision(np.zeros((3, 2)), [[10, 0]] * 3, [[100, 0], [50, 0], [-10, 0]], [[-10, 0]] * 3, [2, 2, 2])
    assert t.shape == (3,) and t[0] == pytest.approx(4.9) and t[1] == pytest.approx(2.4) and t[2] == np.inf
    with pytest.raises(ValueError, match="radius_m"):
        time_to_collision([0, 0], [1, 0], [5, 0], [0, 0], -1.0)
    with pytest.raises(ValueError, match="pos_a"):
        time_to_collision([0, 0, 0], [1, 0], [5, 0], [0, 0], 1.0)


def test_vehicle_ttc_of_a_bus_is_its_length_not_a_disc():
    """Two buses nose to tail: the first disc pair to touch is the rear of one and the front of the other."""
    size = np.array([12.0, 2.5, 3.0])
    t = vehicle_ttc([0, 0], [10, 0], size, 0.0, [20, 0], [0, 0], size, 0.0)
    assert t == pytest.approx((20 - 12) / 10)


def test_ground_gaps_match_bullet_closest_points():
    rng = np.random.default_rng(0)
    n = 40
    xy = rng.uniform(-8, 8, (n, 2))
    size = np.column_stack([rng.uniform(1.5, 10, n), rng.uniform(0.7, 2.5, n), rng.uniform(1.2, 3, n)])
    yaw = rng.uniform(-np.pi, np.pi, n)
    pairs = np.array([(i, i + 1) for i in range(0, n, 2)])
    centres = np.column_stack([xy, size[:, 2] / 2])
    expected = closest_distances(centres, size, yaw, pairs)
    a, b = pairs.T
    ours = ground_gaps(xy[a], size[a], yaw[a], xy[b], size[b], yaw[b])
    assert np.allclose(ours, expected, atol=1e-3)
    assert (ours == 0).any() and (ours > 0).any()  # both overlapping and separate pairs were tried


def test_post_encroachment_time():
    t = np.arange(0, 6, 0.1)
    a = (t >= 1.0) & (t <= 2.0)
    b = (t >= 3.5) & (t <= 4.0)
    assert post_encroachment_time(t, a, b) == pytest.approx(1.5)
    assert post_encroachment_time(t, b, a) == pytest.approx(1.5)  # whichever comes first
    assert post_encroachment_time(t, a, a) == 0.0
    assert np.isnan(post_encroachment_time(t, a, np.zeros_like(a)))
    with pytest.raises(ValueError, match="increase"):
        post_encroachment_time(t[::-1], a, b)


def test_events_hysteresis_duration_and_gaps():
    t = np.arange(12) * 0.1
    v = np.array([5, 1, 1.3, 1, 5, 5, 1, 5, 1, 1, 1, 5], float)
    # on below 1.2, off above 1.5: the first dip stays one event through 1.3; the single-sample dip is dropped
    same = lambda got, want: len(got) == len(want) and np.allclose(got, want)
    assert same(extract_events(v, t, 1.2, 1.5, min_duration_s=0.15), [(0.1, 0.3, 0.1), (0.8, 1.0, 0.8)])
    # without hysteresis 1.3 ends the first event
    assert same(extract_events(v, t, 1.2, None)[:2], [(0.1, 0.1, 0.1), (0.3, 0.3, 0.3)])
    gappy = np.array([1, 1, np.nan, 1, 1, np.nan, np.nan, np.nan, 1, 1, 5, 5], float)
    assert same(extract_events(gappy, t, 2.0, max_gap_s=0.15), [(0.0, 0.4, 0.0), (0.8, 0.9, 0.8)])
    with pytest.raises(ValueError, match="off must be at least on"):
        extract_events(v, t, 2.0, 1.0)


def _events_by_state_machine(values, times, on, off, min_duration_s, max_gap_s):
    """The event rule read literally, one sample at a time: the reference for the vectorised one."""
    events, start, last, low_t, low_v = [], None, None, None, np.inf
    for t, v in zip(times, values):
        if np.isnan(v):
            if start is not None and t - last > max_gap_s + 1e-9:
                if last - start >= min_duration_s - 1e-9:
                    events.append((start, last, low_t))
                start = None
        elif start is None:
            if v < on:
                start, last, low_t, low_v = t, t, t, v
        elif v > off:
            if last - start >= min_duration_s - 1e-9:
                events.append((start, last, low_t))
            start = None
        else:
            last = t
            if v < low_v:
                low_t, low_v = t, v
    if start is not None and last - start >= min_duration_s - 1e-9:
        events.append((start, last, low_t))
    return events


_SERIES = st.lists(st.one_of(st.sampled_from([0.5, 1.0, 1.3, 1.6, 3.0]), st.just(float("nan"))), max_size=40)


@settings(max_examples=300, deadline=None)
@given(st.lists(_SERIES, min_size=1, max_size=4), st.sampled_from([1.0, 1.4]), st.sampled_from([0.0, 0.15, 0.35]),
       st.sampled_from([0.0, 0.2]), st.booleans())
def test_grouped_events_follow_the_rule_sample_by_sample(series, on, max_gap_s, min_duration_s, uneven):
    off = 1.5 * on
    values, times, groups, want = [], [], [], []
    for g, v in enumerate(series):
        t = np.cumsum(np.where(np.arange(len(v)) % 3 == 2, 0.25, 0.1)) if uneven else np.arange(len(v)) * 0.1
        want += [(g, *e) for e in _events_by_state_machine(np.array(v), t, on, off, min_duration_s, max_gap_s)]
        values.append(v), times.append(t), groups.append(np.full(len(v), g))
    got = grouped_events(np.concatenate(values), np.concatenate(times), np.concatenate(groups), on, off,
                         min_duration_s, max_gap_s)
    rows = list(zip(got["group"].tolist(), got["start"], got["end"], got["t_min"]))
    assert len(rows) == len(want) and all(r[0] == w[0] and np.allclose(r[1:], w[1:]) for r, w in zip(rows, want))
    v_all = np.concatenate(values)
    assert all(v_all[i] == min(v_all[(np.concatenate(groups) == g) & (np.concatenate(times) >= s - 1e-9)
                                     & (np.concatenate(times) <= e + 1e-9)]) for i, g, s, e in
               zip(got["index_min"], got["group"], got["start"], got["end"]))


@settings(max_examples=200, deadline=None)
@given(_SERIES, st.sampled_from([0.0, 0.15, 0.35]))
def test_frames_left_out_cut_events_as_missing_samples_do(values, max_gap_s):
    """A track pair's series leaves out the frames where it is not seen; the truth holds nan there.
    With the frame step, both give the same events."""
    v = np.array(values, float)
    t = np.arange(len(v)) * 0.1
    kept = ~np.isnan(v)
    with_nan = grouped_events(v, t, np.zeros(len(v)), 1.0, 1.5, 0.0, max_gap_s)
    left_out = grouped_events(v[kept], t[kept], np.zeros(kept.sum()), 1.0, 1.5, 0.0, max_gap_s, step_s=0.1)
    for key in ("start", "end", "t_min"):
        assert np.allclose(with_nan[key], left_out[key])


@settings(max_examples=100, deadline=None)
@given(st.lists(st.lists(st.one_of(st.floats(-50, 50), st.just(float("nan"))), max_size=25), min_size=1, max_size=4),
       st.sampled_from([0.25, 0.5, 1.5]))
def test_causal_line_of_grouped_series_is_each_windows_least_squares_line(series, window_s):
    values, times, groups = [], [], []
    for g, v in enumerate(series):
        values.append(np.array(v, float)), groups.append(np.full(len(v), g))
        times.append(30.0 * g + np.cumsum(0.05 + 0.1 * (np.arange(len(v)) % 4)))
    d, t, g = np.concatenate(values), np.concatenate(times), np.concatenate(groups)
    level, slope = causal_line(d, t, window_s, g)
    for i in range(len(d)):
        window = (g == g[i]) & ~np.isnan(d) & (t <= t[i]) & (t >= t[i] - window_s - 1e-9)
        if np.isnan(d[i]) or window.sum() < 2:
            assert np.isnan(level[i]) and np.isnan(slope[i])
        else:
            b, a = np.polyfit(t[window] - t[i], d[window], 1)
            assert np.isclose(slope[i], b, atol=1e-6) and np.isclose(level[i], a, atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=30))
def test_frame_pairs_are_every_two_detections_of_a_frame_once(frames):
    frames = np.array(frames, dtype=np.int64)
    want = [(i, j) for i in range(len(frames)) for j in range(i + 1, len(frames)) if frames[i] == frames[j]]
    got = frame_pairs(frames)
    assert got.shape == (len(want), 2) and sorted(map(tuple, got.tolist())) == want


def test_ttc_from_a_linear_distance_is_exact():
    t = np.arange(0, 3, 0.1)
    d = 20 - 5 * t
    smoothed, rate, ttc = ttc_from_distance(d, t, window_s=0.5)
    assert np.isnan(ttc[0])  # one sample is no line
    assert np.allclose(rate[1:], -5) and np.allclose(smoothed[1:], d[1:])
    assert np.allclose(ttc[1:], d[1:] / 5)
    _, _, apart = ttc_from_distance(5 + 2 * t, t)
    assert np.all(apart[1:] == np.inf)


def test_tracker_keeps_identities_through_a_short_occlusion():
    frames, boxes = [], []
    for f in range(12):
        frames.append(f); boxes.append([10 + 3 * f, 10, 40 + 3 * f, 30])  # moving right
        if not 4 <= f <= 6:  # hidden for three frames
            frames.append(f); boxes.append([200 - 2 * f, 50, 230 - 2 * f, 80])
    ids = track_boxes(frames, boxes, max_missed=5)
    right = ids[np.array(boxes)[:, 1] == 10]
    left = ids[np.array(boxes)[:, 1] == 50]
    assert len(set(right)) == 1 and len(set(left)) == 1 and right[0] != left[0]
    assert len(set(track_boxes(frames, boxes, max_missed=1)[np.array(boxes)[:, 1] == 50])) == 2  # lost without coasting
    with pytest.raises(ValueError, match="min_iou"):
        track_boxes(frames, boxes, min_iou=0)


def test_homography_is_exact_on_the_ground():
    camera = intersection_camera()
    rng = np.random.default_rng(1)
    ground = rng.uniform(2, 25, (50, 2))
    pixels = camera.project(np.column_stack([ground, np.zeros(50)]))
    keep = np.isfinite(pixels).all(1)
    back = pixels_to_ground(ground_homography(camera), pixels[keep])
    assert np.allclose(back, ground[keep], atol=1e-3)
    with pytest.raises(ValueError, match="points_xy"):
        ground_homography(camera, np.zeros((3, 2)))



def _aligned_pairs(camera, gaps, length=4.0, shift_m=0.0):
    """One frame per gap: two cars of ``length`` nose to tail along the camera's side axis, 14 m in
    front of it, their true closest gap ``gap``; each box's bottom centre is the pixel of its car's
    centre moved ``shift_m`` along that axis (0: the ground point is the centre itself)."""
    forward = camera.rotation[0][:2] / np.linalg.norm(camera.rotation[0][:2])
    side = np.array([forward[1], -forward[0]])
    base = camera.position[:2] + 14.0 * forward
    rows = {k: [] for k in ("frame", "box", "centroid", "size", "yaw")}
    for f, gap in enumerate(gaps):
        for k, along in enumerate((-(length + gap) / 2, (length + gap) / 2)):
            centre = base + along * side
            point = centre + (shift_m if k else -shift_m) * side
            u, v = camera.project(np.array([*point, 0.0]))
            rows["frame"].append(f)
            rows["box"].append([u - 15, v - 25, u + 15, v])
            rows["centroid"].append([*centre, 0.7])
            rows["size"].append([length, 1.8, 1.5])
            rows["yaw"].append(float(np.arctan2(side[1], side[0])))
    return {k: np.asarray(v, float if k != "frame" else np.int64) for k, v in rows.items()}


def test_the_homography_estimates_the_closest_gap_after_its_offset():
    from thesislib.traffic.close_calls.pipeline import GapHomography, calibrate_homography, distances

    camera = intersection_camera()
    matrix = ground_homography(camera)
    near, far = [1.0, 2.0, 3.5, 5.0, 8.0], [15.0, 20.0]
    # near pairs: the bottom centres are the cars' centres, 4 m (one length) further apart than
    # their gap; far pairs (beyond NEAR_M) are built 9 m off, and must not move the offset
    det = {k: np.concatenate([a, b]) for (k, a), b in zip(_aligned_pairs(camera, near).items(),
                                                         _aligned_pairs(camera, far, shift_m=2.5).values())}
    det["frame"][len(near) * 2:] += len(near)
    calibrated = calibrate_homography(matrix, [(None, det)])
    assert calibrated.offset_m == pytest.approx(4.0, abs=0.01)
    seen = {"pairs": frame_pairs(det["frame"]), "boxes": det["box"]}
    truth, _ = distances("oracle", det, seen)
    assert np.allclose(truth, near + far, atol=1e-6)
    gap, xy = distances("homography", det, seen, homography=calibrated)
    assert np.allclose(gap[:len(near)], near, atol=0.01)  # the closest gap itself, not the centres' distance
    bare, _ = distances("homography", det, seen, homography=GapHomography(matrix))
    assert np.allclose(bare[:len(near)] - gap[:len(near)], 4.0, atol=0.01)
    assert xy.shape == (len(near) + len(far), 2, 2)
    with pytest.raises(ValueError, match="GapHomography"):
        distances("homography", det, seen, homography=matrix)
    with pytest.raises(ValueError, match="near_m"):
        calibrate_homography(matrix, [(None, det)], near_m=0)
    assert calibrate_homography(matrix, [], near_m=5).offset_m == 0.0


def test_traffic_is_deterministic_and_checked():
    a, b = simulate_traffic(4, seconds=5), simulate_traffic(4, seconds=5)
    for field in ("xy", "yaw", "speed", "size", "path"):
        assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=True)
    assert not np.array_equal(simulate_traffic(5, seconds=5).size, a.size)
    moving = a.speed[a.present]
    assert moving.max() <= 14.0 + 1e-9 and moving.min() >= 0  # IDM keeps speeds below the desired
    with pytest.raises(ValueError, match="risky_rate"):
        simulate_traffic(0, risky_rate=1.5)
    with pytest.raises(ValueError, match="seed"):
        simulate_traffic(-1)


def test_path_table_places_every_vehicle_as_its_own_path_does():
    paths = make_paths()
    rng = np.random.default_rng(4)
    which, s = rng.integers(0, len(paths), 400), rng.uniform(-5.0, 130.0, 400)  # past both ends too
    pos, heading = PathTable(paths).at(which, s)
    for k in range(len(s)):
        p, h = paths[which[k]].at(s[k])
        assert np.allclose(pos[k], p, atol=1e-9) and abs(np.angle(np.exp(1j * (heading[k] - h)))) < 1e-9


def test_paths_conflict_as_they_should():
    paths = make_paths()
    conflicts = conflict_matrix(paths)
    index = {(p.approach, p.movement, k % 4): k for k, p in enumerate(paths)}
    west_through, east_through = index[(0, "through", 0)], index[(1, "through", 0)]
    south_through, east_left = index[(2, "through", 0)], index[(1, "left", 2)]
    assert not conflicts[west_through, east_through]  # opposite directions keep their lanes
    assert conflicts[west_through, south_through]  # crossing roads
    assert conflicts[west_through, east_left]  # a left turn crosses the opposing traffic
    assert np.array_equal(conflicts, conflicts.T)


def test_events_match_one_to_one():
    truth = [{"a": 3, "b": 7, "start": 1.0, "end": 2.0}]
    vehicle_of_track = np.array([3, 7, 9])
    hit = {"tracks": (0, 1), "start": 1.5, "end": 2.5}
    again = {"tracks": (0, 1), "start": 1.8, "end": 2.2}
    other = {"tracks": (0, 2), "start": 1.5, "end": 2.5}
    late = {"tracks": (0, 1), "start": 4.5, "end": 5.0}
    assert match_events([hit, again, other, late], truth, vehicle_of_track)[:3] == (1, 3, 0)
    assert match_events([], truth, vehicle_of_track)[:3] == (0, 0, 1)


def test_auc_and_average_precision_against_definitions():
    rng = np.random.default_rng(2)
    scores = rng.integers(0, 5, 60).astype(float)  # ties on purpose
    labels = rng.random(60) < 0.3
    pos, neg = scores[labels], scores[~labels]
    brute = np.mean([(p > n) + 0.5 * (p == n) for p in pos for n in neg])
    assert roc_auc(scores, labels) == pytest.approx(brute)
    assert average_precision([3, 2, 1], [True, False, True]) == pytest.approx(0.5 * 1 + 0.5 * 2 / 3)
    assert average_precision([1, 1, 1], [True, False, False]) == pytest.approx(1 / 3)  # ties count together
    assert np.isnan(roc_auc([1, 2], [True, True]))


def test_estimate_of_a_mean_is_the_t_interval():
    """With one run, the jackknife of a mean over items is the textbook Student interval."""
    x = np.array([1.0, 3.0, 2.0, 5.0, 4.0])
    e = estimate(lambda runs, items: x[items].mean(), 1, len(x))
    half = scipy_stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
    assert e.value == pytest.approx(3.0) and e.low == pytest.approx(3 - half) and e.high == pytest.approx(3 + half)
    flat = estimate(lambda runs, items: 1.0, 3, 4)
    assert flat.low == -np.inf and flat.high == np.inf
    with pytest.raises(ValueError, match="runs"):
        estimate(lambda r, i: 0.0, 0, 3)


def test_notebook_parameters_are_checked():
    from thesislib.profiles import resolve_notebook

    with pytest.raises(ValueError, match="ttc_s"):
        resolve_notebook("08_close_calls", "smoke", ttc_s=-1.0)
    with pytest.raises(ValueError, match="n_test_sequences"):
        resolve_notebook("08_close_calls", "smoke", n_test_sequences=0)


def test_count_ratio_pools_items_averages_runs_and_leaves_no_prediction_undefined():
    from thesislib.traffic.close_calls.pipeline import count_ratio

    counts = np.array([[[1, 1, 0], [1, 0, 2]], [[0, 0, 1], [0, 0, 3]]], float)  # (runs, items, [tp, fp, fn])
    precision = count_ratio(counts, 0, [0, 1])
    assert precision([0], [0, 1]) == pytest.approx(2 / 3)  # pooled over the items
    assert np.isnan(precision([1], [0, 1]))  # a run without predictions: undefined, not 0
    assert count_ratio(counts, 0, [0, 2])([0, 1], [0, 1]) == pytest.approx((2 / 4 + 0) / 2)  # recall, run mean


def test_noisy_series_draws_each_noise_once_and_run_counts_sum_the_draws():
    from thesislib.traffic.close_calls.pipeline import estimated_series, noisy_series, observed, run_counts
    from thesislib.traffic.sim.sequences import observe, pair_truth, true_events

    traffic = simulate_traffic(3, seconds=8.0, warm_up_s=20.0)
    camera = intersection_camera()
    det = observe(traffic, camera)
    out = noisy_series([(traffic, det)], ("pixel_gap", "oracle"), None, None, 0.2, 2, 0, 1, 4)
    assert len(out["oracle"][0]) == 2 and len(out["pixel_gap"][0]) == 2
    for k in range(2):  # draw k of sequence 0 of run 1 takes the noise of [seed, run, sequence, tag, k]
        seen = observed(det, 0.2, np.random.default_rng([0, 1, 0, 4, k]))
        alone, _ = estimated_series(det, seen, traffic.times, "pixel_gap")
        assert [s["tracks"] for s in alone] == [s["tracks"] for s in out["pixel_gap"][0][k][0]]
        assert all(np.allclose(a["ttc"], b["ttc"], equal_nan=True) for a, b in zip(alone, out["pixel_gap"][0][k][0]))
    truth = [true_events(traffic, pair_truth(traffic), camera)]
    both = run_counts([out["oracle"]], truth, [(traffic, det)], 1.5)
    one = [run_counts([[[draw]]], truth, [(traffic, det)], 1.5)[0, 0] for draw in out["oracle"][0]]
    assert both.shape == (1, 1, 3) and np.array_equal(both[0, 0], one[0] + one[1])
