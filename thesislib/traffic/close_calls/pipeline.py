"""From boxes to close calls: the pipeline of notebook 08 (beyond the thesis).

Per frame the detections' boxes (the thesis's corner boxes with its box noise; no vehicle
detector) are tracked (:func:`thesislib.traffic.close_calls.tracking.track_boxes`), and every pair of boxes
of a frame gets a distance from one **estimator**:

- ``distance_module``: D_d^no-pixel of Section 4.5 trained on the closest distance (notebook 06's
  extension), which also gives both vehicles' positions;
- ``homography``: the distance between the ground points of the boxes' bottom centres under a
  ground-plane homography (a practitioner's calibration, no learning), less a length offset
  chosen on the validation sequences (:func:`calibrate_homography`), so that it estimates the
  same closest gap between the vehicles as the others, not the distance between two points on
  their near sides (:class:`GapHomography`);
- ``pixel_gap``: the gap between the two boxes in pixels (0 when they overlap);
- ``oracle``: the true closest distance of the detected pairs, which measures what tracking,
  smoothing and the TTC rule lose on their own.

Each track pair's distance series becomes a smoothed distance, its rate and a TTC
(:func:`thesislib.traffic.safety.ttc_from_distance`), in seconds whatever the estimator's unit;
a close call is an interval where that TTC stays below the estimator's threshold, chosen on
validation sequences. Events are matched one to one with the ground truth's
(:func:`thesislib.traffic.sim.sequences.true_events`): same two vehicles, overlapping in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment
from scipy.stats import rankdata

from ...arguments import integer
from ..sim.boxes import noisy_boxes
from ..safety import (EVENT_RULE, EventRule, box_gap_px, causal_line, ground_gaps, pixels_to_ground,
                      time_to_collision, ttc_from_distance)
from .tracking import track_boxes

ESTIMATORS = ("distance_module", "homography", "pixel_gap", "oracle")


def frame_pairs(frames) -> np.ndarray:
    """Rows ``(i, j)``, ``i < j``, of every two detections of one frame (``frames`` ``(K,)``)."""
    frames = np.asarray(frames, dtype=np.int64)
    order = np.argsort(frames, kind="stable")  # by frame, each frame's detections in their order
    f = frames[order]
    after = np.searchsorted(f, f, side="right") - np.arange(len(f)) - 1  # the frame's detections after each one
    first = np.repeat(np.arange(len(f)), after)
    second = first + 1 + np.arange(len(first)) - np.repeat(np.cumsum(after) - after, after)
    return np.column_stack([order[first], order[second]]).astype(np.int64).reshape(-1, 2)


def observed(det: dict, k_noise: float, rng: np.random.Generator) -> dict:
    """The detections as a camera system sees them: noisy boxes and their track ids."""
    boxes = noisy_boxes(det["box"], k_noise, rng) if len(det["box"]) else det["box"]
    return {"boxes": boxes, "track": track_boxes(det["frame"], boxes), "pairs": frame_pairs(det["frame"])}


NEAR_M = 10.0  # the offset is fitted on the pairs whose true closest gap is at most this: where close calls happen


@dataclass(frozen=True)
class GapHomography:
    """The homography estimator: ``matrix`` (:func:`thesislib.traffic.safety.ground_homography`)
    maps each box's bottom centre to the ground, and the pair's closest gap is estimated as the
    distance between the two ground points less ``offset_m`` (clipped at 0)."""

    matrix: np.ndarray
    offset_m: float = 0.0

    def ground_points(self, boxes: np.ndarray) -> np.ndarray:
        """``(N, 2)`` ground points of the boxes' bottom centres."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        return pixels_to_ground(self.matrix, np.column_stack([(boxes[:, 0] + boxes[:, 2]) / 2, boxes[:, 3]]))

    def gaps(self, boxes: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per pair ``(i, j)`` of ``pairs``: the estimated closest gap ``(P,)`` and the two ground
        points ``(P, 2, 2)``."""
        ground = self.ground_points(boxes)
        a, b = np.asarray(pairs, np.int64).reshape(-1, 2).T
        centres = np.linalg.norm(ground[a] - ground[b], axis=1)
        return np.maximum(centres - self.offset_m, 0.0), np.stack([ground[a], ground[b]], axis=1)


def calibrate_homography(matrix: np.ndarray, sequences, near_m: float = NEAR_M) -> GapHomography:
    """The :class:`GapHomography` of ``matrix`` whose offset is the median, over every pair of
    boxes of every frame of ``sequences`` (``[(traffic, detections)]``: the validation split, its
    boxes without noise) whose true closest gap is at most ``near_m``, of the ground points'
    distance less that true gap: the length by which the bottom-centre distance overstates the
    gap where close calls happen. With no such pair the offset is 0."""
    near_m = float(near_m)
    if not near_m > 0:
        raise ValueError(f"near_m must be positive (metres), got {near_m!r}")
    bare = GapHomography(np.asarray(matrix, float))
    excess = []
    for _, det in sequences:
        pairs = frame_pairs(det["frame"])
        if not len(pairs):
            continue
        truth, _ = distances("oracle", det, {"pairs": pairs, "boxes": det["box"]})
        centres, _ = bare.gaps(det["box"], pairs)
        near = truth <= near_m
        excess.append(centres[near] - truth[near])
    excess = np.concatenate(excess) if excess else np.zeros(0)
    return GapHomography(bare.matrix, float(np.median(excess)) if len(excess) else 0.0)


@torch.no_grad()
def distances(estimator: str, det: dict, seen: dict, model=None, homography=None):
    """Per pair of ``seen["pairs"]``: the estimator's distance ``(P,)`` and the two vehicles' ground
    positions ``(P, 2, 2)`` (``None`` for ``pixel_gap``, which has no place); ``homography`` is a
    :class:`GapHomography`."""
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(ESTIMATORS)}; got {estimator!r}")
    a, b = seen["pairs"].T
    boxes = seen["boxes"]
    if estimator == "distance_module":
        if model is None:
            raise ValueError("the distance_module estimator needs model (a trained no-pixel DistanceModule)")
        device = next(model.parameters()).device
        model.eval()
        p_a, p_b, d = model(None, None, torch.as_tensor(boxes, dtype=torch.float32, device=device),
                            torch.as_tensor(seen["pairs"], device=device))
        xy = torch.stack([p_a[:, :2], p_b[:, :2]], dim=1).cpu().numpy()
        return np.maximum(d.cpu().numpy(), 0.0), xy
    if estimator == "homography":
        if not isinstance(homography, GapHomography):
            raise ValueError("the homography estimator needs homography, a GapHomography (calibrate_homography of "
                             f"thesislib.traffic.safety.ground_homography); got {type(homography).__name__}")
        return homography.gaps(boxes, seen["pairs"])
    if estimator == "pixel_gap":
        return box_gap_px(boxes[a], boxes[b]), None
    gap = ground_gaps(det["centroid"][a, :2], det["size"][a], det["yaw"][a], det["centroid"][b, :2], det["size"][b],
                      det["yaw"][b])
    return gap, np.stack([det["centroid"][a, :2], det["centroid"][b, :2]], axis=1)


def track_vehicles(det: dict, track: np.ndarray) -> np.ndarray:
    """The vehicle most of each track's boxes belong to, ``(tracks,)``."""
    out = np.full(track.max() + 1 if len(track) else 0, -1, dtype=np.int64)
    for t in range(len(out)):
        values, counts = np.unique(det["vehicle"][track == t], return_counts=True)
        out[t] = values[np.argmax(counts)]
    return out


def pair_series(det: dict, seen: dict, distance: np.ndarray, xy, times: np.ndarray, window_s: float = 0.5,
                lateral_m: float = 2.0) -> list[dict]:
    """One series per pair of tracks: ``tracks``, ``frames``, ``d`` (raw), ``ttc``, ``xy`` (the
    pair's midpoint per frame, or ``None``).

    With positions ``xy`` ``(P, 2, 2)``, each vehicle's position and velocity are the causal
    least-squares line through its last ``window_s`` seconds of positions; a pair is on a
    collision course when, holding those velocities, their centres would pass within
    ``lateral_m`` (about two half widths), and its TTC is then the smoothed distance over the
    closing speed (``inf`` otherwise) -- so a pair that passes side by side is no close call.
    Without positions (``pixel_gap``) TTC is the smoothed distance over its closing speed
    (:func:`thesislib.traffic.safety.ttc_from_distance`).
    """
    a, b = seen["pairs"].T
    ta, tb = seen["track"][a], seen["track"][b]
    key = np.minimum(ta, tb) * (seen["track"].max() + 1) + np.maximum(ta, tb) if len(a) else np.zeros(0, np.int64)
    frames = det["frame"][a]
    order = np.lexsort((frames, key))
    k, f = key[order], frames[order]
    keep = np.concatenate([[True], (np.diff(k) != 0) | (np.diff(f) > 0)]) if len(k) else np.zeros(0, bool)
    order, k, f = order[keep], k[keep], f[keep]  # two boxes of a frame on one track: the first is kept
    new = np.concatenate([[True], np.diff(k) != 0]) if len(k) else np.zeros(0, bool)
    starts, group = np.flatnonzero(new), np.cumsum(new) - 1  # every track pair is a series of its own
    t = times[f]
    d = distance[order]
    if xy is None:
        _, _, ttc = ttc_from_distance(d, t, window_s, group)
        mid = None
    else:
        first = ta[order] <= tb[order]  # each sample's vehicles in the order of their tracks (their boxes' may swap)
        p = np.where(first[:, None, None], xy[order], xy[order][:, ::-1])
        lines = [causal_line(p[:, v, c], t, window_s, group) for v in (0, 1) for c in (0, 1)]
        pos = np.stack([np.stack([lines[0][0], lines[1][0]], -1), np.stack([lines[2][0], lines[3][0]], -1)], 1)
        vel = np.stack([np.stack([lines[0][1], lines[1][1]], -1), np.stack([lines[2][1], lines[3][1]], -1)], 1)
        gap, _ = causal_line(d, t, window_s, group)
        dp, dv = pos[:, 1] - pos[:, 0], vel[:, 1] - vel[:, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            closing = -np.sum(dp * dv, -1) / np.linalg.norm(dp, axis=-1)
            t_close = -np.sum(dp * dv, -1) / np.sum(dv * dv, -1)
            miss = np.linalg.norm(dp + np.clip(t_close, 0, None)[:, None] * dv, axis=-1)
            ttc = np.where((closing > 0) & (miss < lateral_m), np.maximum(gap, 0) / closing, np.inf)
        ttc = np.where(np.isnan(gap) | np.isnan(closing), np.nan, ttc)
        mid = p.mean(axis=1)
    low, high = np.minimum(ta[order], tb[order]), np.maximum(ta[order], tb[order])
    bounds = list(zip(starts, [*starts[1:], len(k)]))
    return [{"tracks": (int(low[i]), int(high[i])), "frames": f[i:j], "d": d[i:j], "ttc": ttc[i:j],
             "xy": None if mid is None else mid[i:j]} for i, j in bounds]


def series_events(series: list[dict], times: np.ndarray, ttc_s: float, rule: EventRule = EVENT_RULE) -> list[dict]:
    """Close calls of the estimated series at threshold ``ttc_s``, cut by the same ``rule`` as the
    truth's (:data:`thesislib.traffic.safety.EVENT_RULE`); each with ``tracks``, ``start``, ``end``,
    ``t_min`` and ``xy`` (the pair's midpoint at the sample of the smallest TTC). The frames where a
    pair is not tracked are left out of its series; they count as missing samples, as the truth's
    ``nan`` do, so a hole longer than the rule's gap ends an event on both sides alike."""
    if not series:
        return []
    lengths = np.array([len(s["frames"]) for s in series])
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    step = float(np.median(np.diff(times))) if len(times) > 1 else None  # a track pair's frames not seen: left out
    found = rule.grouped(np.concatenate([s["ttc"] for s in series]), times[np.concatenate([s["frames"] for s in series])],
                         np.repeat(np.arange(len(series)), lengths), ttc_s, step)
    events = []
    for g, start, end, t_min, k in zip(found["group"], found["start"], found["end"], found["t_min"], found["index_min"]):
        s = series[g]
        events.append({"tracks": s["tracks"], "start": float(start), "end": float(end), "t_min": float(t_min),
                       "xy": None if s["xy"] is None else s["xy"][k - offsets[g]].tolist()})
    return events


def match_events(estimated: list[dict], truth: list[dict], vehicle_of_track: np.ndarray,
                 tolerance_s: float = 1.0) -> tuple[int, int, int, list[tuple[int, int]]]:
    """``(tp, fp, fn, matches)``: estimated events matched one to one (``linear_sum_assignment``,
    largest overlap) to true events of the same two vehicles whose intervals, widened by
    ``tolerance_s``, overlap. ``matches`` lists ``(estimated index, true index)``."""
    if not estimated or not truth:
        return 0, len(estimated), len(truth), []
    score = np.zeros((len(estimated), len(truth)))
    for i, e in enumerate(estimated):
        pair = {int(vehicle_of_track[e["tracks"][0]]), int(vehicle_of_track[e["tracks"][1]])}
        for j, g in enumerate(truth):
            if pair == {g["a"], g["b"]}:
                overlap = min(e["end"], g["end"]) - max(e["start"], g["start"]) + 2 * tolerance_s
                if overlap > 0:
                    score[i, j] = overlap
    rows, cols = linear_sum_assignment(-score)
    matches = [(int(r), int(c)) for r, c in zip(rows, cols) if score[r, c] > 0]
    return len(matches), len(estimated) - len(matches), len(truth) - len(matches), matches


def anticipation(series: list[dict], truth: list[dict], vehicle_of_track: np.ndarray, times: np.ndarray,
                 lead_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Scores and labels for predicting, from frames up to ``t - lead_s`` only, whether a pair is in a
    close call at ``t``: the sample at ``t`` of a track pair scores ``-TTC`` estimated at
    ``t - lead_s`` (constant velocity: the ranking of the TTC then), labelled by the truth at ``t``."""
    step = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    shift = int(round(lead_s / step))
    events_of = {}
    for g in truth:
        events_of.setdefault(frozenset((g["a"], g["b"])), []).append((g["start"], g["end"]))
    scores, labels = [], []
    for s in series:
        target = s["frames"] + shift
        ok = (target < len(times)) & ~np.isnan(s["ttc"])
        if not ok.any():
            continue
        t = times[target[ok]]
        pair = frozenset((int(vehicle_of_track[s["tracks"][0]]), int(vehicle_of_track[s["tracks"][1]])))
        label = np.zeros(len(t), bool)
        for start, end in events_of.get(pair, ()):
            label |= (t >= start - 1e-9) & (t <= end + 1e-9)
        scores.append(-np.minimum(s["ttc"][ok], 1e6))
        labels.append(label)
    if not scores:
        return np.zeros(0), np.zeros(0, bool)
    return np.concatenate(scores), np.concatenate(labels)


def roc_auc(scores, labels) -> float:
    """Area under the ROC curve (the Mann-Whitney statistic, ties counted half); ``nan`` without both
    classes."""
    scores, labels = np.asarray(scores, float), np.asarray(labels, bool)
    n_pos, n_neg = labels.sum(), (~labels).sum()
    if not n_pos or not n_neg:
        return float("nan")
    ranks = rankdata(scores)
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def average_precision(scores, labels) -> float:
    """Area under the precision-recall curve as a sum of precision at each recall step, tied scores
    taken together; ``nan`` without positives."""
    scores, labels = np.asarray(scores, float), np.asarray(labels, bool)
    if not labels.any():
        return float("nan")
    order = np.argsort(-scores, kind="stable")
    s, y = scores[order], labels[order]
    last = np.concatenate([np.flatnonzero(np.diff(s) != 0), [len(s) - 1]])  # end of each group of ties
    tp = np.cumsum(y)[last]
    precision = tp / (last + 1)
    recall_step = np.diff(np.concatenate([[0], tp])) / labels.sum()
    return float(np.sum(precision * recall_step))


def roc_curve(scores, labels, points: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """False- and true-positive rates at ``points`` thresholds (for a figure)."""
    scores, labels = np.asarray(scores, float), np.asarray(labels, bool)
    cuts = np.unique(np.quantile(scores, np.linspace(0, 1, points)))[::-1]
    tpr = np.array([(scores[labels] >= c).mean() for c in cuts])
    fpr = np.array([(scores[~labels] >= c).mean() for c in cuts])
    return np.concatenate([[0], fpr, [1]]), np.concatenate([[0], tpr, [1]])


def cell_counts(points, extent, cell_m: float = 2.5) -> np.ndarray:
    """Counts of ``points`` ``(n, 2)`` on a grid of ``cell_m`` cells over ``extent`` = (x0, x1, y0,
    y1), before smoothing: counts add up over sequences, so a jackknife sums them instead of
    binning every subset again."""
    x0, x1, y0, y1 = extent
    bins = (np.arange(x0, x1 + cell_m / 2, cell_m), np.arange(y0, y1 + cell_m / 2, cell_m))
    points = np.asarray(points, float).reshape(-1, 2)
    return np.histogram2d(points[:, 0], points[:, 1], bins=bins)[0]


def smooth(counts: np.ndarray, sigma_cells: float = 1.0) -> np.ndarray:
    """A map of :func:`cell_counts`, smoothed by a Gaussian of ``sigma_cells`` cells."""
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(np.asarray(counts, float), sigma_cells)


def heatmap(points, extent, cell_m: float = 2.5, sigma_cells: float = 1.0) -> np.ndarray:
    """Smoothed counts of event locations ``(n, 2)`` on a grid over ``extent`` = (x0, x1, y0, y1)."""
    return smooth(cell_counts(points, extent, cell_m), sigma_cells)


def map_agreement(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two heatmaps' cells (``nan`` when one is flat)."""
    a, b = a.ravel(), b.ravel()
    if a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def estimated_series(det: dict, seen: dict, times: np.ndarray, estimator: str, model=None, homography=None,
                     window_s: float = 0.5, known=None) -> tuple[list[dict], np.ndarray]:
    """One sequence through one estimator: its track-pair series and each track's vehicle.
    ``known``: the estimator's ``(distance, positions)`` of these pairs, already computed (the
    oracle's, which no box noise changes, once per sequence for every run and draw)."""
    d, xy = known if known is not None else distances(estimator, det, seen, model, homography)
    return pair_series(det, seen, d, xy, times, window_s), track_vehicles(det, seen["track"])


def event_counts(series: list[dict], vehicle_of_track: np.ndarray, truth: list[dict], times: np.ndarray,
                 ttc_s: float) -> tuple[np.ndarray, list[dict], list[tuple[int, int]]]:
    """``[tp, fp, fn]`` of one sequence at threshold ``ttc_s``, its estimated events and the matches."""
    events = series_events(series, times, ttc_s)
    tp, fp, fn, matches = match_events(events, truth, vehicle_of_track)
    return np.array([tp, fp, fn], float), events, matches


def noisy_series(sequences, estimators, model, homography, k_noise: float, noise_draws: int, seed: int, run: int,
                 tag: int) -> dict[str, list[list[tuple[list[dict], np.ndarray]]]]:
    """Run ``run``'s draws of noisy boxes and their tracks for every sequence of ``sequences``
    (``[(traffic, detections)]``), through each estimator: ``{estimator: [[(series, each track's
    vehicle) per draw] per sequence]}``. Draw ``k`` of sequence ``i`` takes its noise from the
    generator of ``[seed, run, i, tag, k]`` (``tag`` tells the splits apart), the same for every
    estimator; the oracle's distances, which no noise changes, are computed once per sequence."""
    integer("noise_draws", noise_draws, low=1)
    out = {est: [[] for _ in sequences] for est in estimators}
    for i, (traffic, det) in enumerate(sequences):
        exact = distances("oracle", det, {"pairs": frame_pairs(det["frame"]), "boxes": det["box"]}) \
            if "oracle" in estimators else None
        for k in range(noise_draws):
            seen = observed(det, k_noise, np.random.default_rng([seed, run, i, tag, k]))
            for est in estimators:
                out[est][i].append(estimated_series(det, seen, traffic.times, est, model, homography,
                                                    known=exact if est == "oracle" else None))
    return out


def run_counts(per_run, truths, sequences, ttc_s: float) -> np.ndarray:
    """``(runs, sequences, 3)``: each run's ``[tp, fp, fn]`` on each sequence at threshold ``ttc_s``,
    summed over its draws; ``per_run[r][i]`` holds run r's draws of sequence i (:func:`noisy_series`)."""
    return np.array([[sum(event_counts(s, vt, truths[i], sequences[i][0].times, ttc_s)[0] for s, vt in draws)
                      for i, draws in enumerate(draws_of_run)] for draws_of_run in per_run])


def count_ratio(counts: np.ndarray, num: int, den) -> "callable":
    """``statistic(runs, items)`` for :func:`thesislib.stats.estimate`: the share ``counts[..., num]``
    of ``counts[..., den]`` (summed columns), pooled over the items and averaged over the runs;
    ``nan`` in a run with nothing to divide by (precision without predictions is undefined)."""
    def share(r, items):
        below = counts[r][items][:, den].sum()
        return counts[r][items][:, num].sum() / below if below > 0 else np.nan
    return lambda runs, items: float(np.mean([share(r, items) for r in runs]))


def training_pairs(sequences, stride: int, image_size):
    """The detections of every ``stride``-th frame of ``sequences`` (``[(traffic, detections)]``) as
    :class:`thesislib.traffic.dataset.VehiclePairs` for D_d^no-pixel, the closest distance between
    ground rectangles as the target."""
    from ..dataset import VehiclePairs

    integer("stride", stride, low=1)
    rows = {k: [] for k in ("frame", "centroid", "box_corners", "size", "yaw")}
    n_frames = 0
    for _, det in sequences:
        keep = det["frame"] % stride == 0
        frames, local = np.unique(det["frame"][keep], return_inverse=True)
        rows["frame"].append(local + n_frames)
        n_frames += len(frames)
        for key, source in (("centroid", "centroid"), ("box_corners", "box"), ("size", "size"), ("yaw", "yaw")):
            rows[key].append(det[source][keep])
    v = {k: np.concatenate(x) for k, x in rows.items()}
    n = len(v["frame"])
    v.update(box_mask=v["box_corners"], kind=np.zeros(n, np.int64), visible_fraction=np.ones(n),
             corners3d=np.zeros((n, 8, 3)))
    gap = lambda veh, p: ground_gaps(veh["centroid"][p[:, 0], :2], veh["size"][p[:, 0]], veh["yaw"][p[:, 0]],
                                     veh["centroid"][p[:, 1], :2], veh["size"][p[:, 1]], veh["yaw"][p[:, 1]])
    return VehiclePairs.from_arrays(v, n_frames, image_size, gap)


def module_run(spec: dict) -> dict:
    """One seed of notebook 08's distance module, as a job of :mod:`thesislib.jobs`: D_d^no-pixel
    trained on the closest distance from every ``stride``-th frame of the sequences
    ``spec["train"]`` = ``[folder, n]`` (a :func:`~thesislib.traffic.sim.sequences.generate_sequences`
    folder, relative to the repository root or absolute), its best epoch chosen on
    ``spec["validation"]``; ``spec["config"]`` holds the :class:`~thesislib.traffic.distance.TrainConfig`
    fields, ``spec["seed"]`` and ``spec["device"]`` (chosen where the job runs). Returns the
    module's ``state`` and its training ``history``; :func:`module_of` makes the module again."""
    from ...reproducibility import choose_device
    from ...results import repo_root
    from ..distance import TrainConfig, train_no_pixel
    from ..sim.sequences import load_sequence

    def pairs(folder, n):
        folder = repo_root() / folder
        return training_pairs([load_sequence(folder, i) for i in range(n)], spec["stride"], tuple(spec["image_size"]))

    model, history = train_no_pixel(pairs(*spec["train"]), pairs(*spec["validation"]), TrainConfig(**spec["config"]),
                                    seed=spec["seed"], device=choose_device(spec["device"]))
    return {"state": model.state_dict(), "history": history}


def planned_seeds(params: dict, train: tuple, validation: tuple, image_size) -> list:
    """Notebook 08's module seeds as jobs of :mod:`thesislib.jobs`, from its resolved ``params`` and
    its training and validation sequences ``(folder, n)``: run r trains seed ``seed + r`` on the
    no-pixel schedule of notebook 06, on the closest distance. The notebook submits them; ``make
    plan-full`` lists them."""
    from dataclasses import asdict, replace

    from ...jobs import Job, relative
    from ..distance import thesis_schedule

    config, _ = thesis_schedule(params["epochs"], 1, min(3, params["epochs"]), params["k_noise"], False,
                                eval_seed=params["seed"])
    spec = lambda r: {"train": [relative(train[0]), int(train[1])], "validation": [relative(validation[0]),
                      int(validation[1])], "stride": params["train_stride"], "image_size": list(image_size),
                      "config": asdict(replace(config, target="closest")), "seed": params["seed"] + r,
                      "device": params["device"]}
    return [Job(module_run, spec(r)) for r in range(params["runs"])]


def seed_work(spec: dict) -> float:
    """A :func:`module_run`'s work in sequence-epochs, for ``make plan-full``'s estimates."""
    return float(spec["config"]["epochs"] * spec["train"][1])


def module_of(result: dict, image_size, device: str = "cpu"):
    """The distance module of a :func:`module_run` result, on ``device``, ready to predict."""
    from ..distance import module_from_state

    return module_from_state(result["state"], False, image_size, device=device).eval()

