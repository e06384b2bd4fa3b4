"""Surrogate safety measures between vehicles on the ground plane (beyond the thesis, notebook 08).

Traffic engineers count *conflicts* instead of waiting for crashes: moments when two road users
would collide if neither changed course. Two measures define them (the FHWA's Surrogate Safety
Assessment Model, SSAM {cite}`gettman2008ssam`, computes both from simulated trajectories):

- **time to collision** (TTC, {cite}`hayward1972near`): with both vehicles holding their current
  velocities, the time until they first touch; ``inf`` when they never do. SSAM's default
  threshold for a conflict is 1.5 s.
- **post-encroachment time** (PET, {cite}`allen1978pet`): at a point where two paths cross, the
  time from the moment the first vehicle leaves the point to the moment the second reaches it
  (SSAM keeps conflicts with PET up to 5 s; 1.5 s or less is a severe one).

Vehicles are oriented rectangles on the ground (centre ``(x, y)``, length, width, yaw). The
disc version of TTC is the textbook one; an elongated vehicle is covered by a row of discs of its
half width (:func:`vehicle_discs`), and a pair's TTC is the smallest over their discs' pairs, a
close cover of the rectangles that keeps the computation closed-form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arguments import integer

SSAM_TTC_S = 1.5  # SSAM's default maximum TTC of a conflict
SEVERE_PET_S = 1.5  # a severe crossing conflict
SSAM_PET_S = 5.0  # SSAM's default maximum PET of a conflict


def time_to_collision(pos_a, vel_a, pos_b, vel_b, radius_m) -> np.ndarray:
    """Seconds until two discs first touch when both keep their velocities.

    Parameters
    ----------
    pos_a, vel_a, pos_b, vel_b : array_like, shape ``(..., 2)``
        Centres (metres) and velocities (metres per second) on the ground plane; broadcast together.
    radius_m : array_like, shape ``(...)``
        The sum of the two discs' radii (metres), non-negative.

    Returns
    -------
    numpy.ndarray, shape ``(...)``
        ``0`` where the discs already touch or overlap, ``inf`` where they never will (moving
        apart, parallel, or passing wide), else the first time their centres are ``radius_m`` apart.
    """
    pos_a, vel_a, pos_b, vel_b = (np.asarray(x, float) for x in (pos_a, vel_a, pos_b, vel_b))
    for name, x in (("pos_a", pos_a), ("vel_a", vel_a), ("pos_b", pos_b), ("vel_b", vel_b)):
        if x.shape[-1:] != (2,):
            raise ValueError(f"{name} must have shape (..., 2) on the ground plane, got {x.shape}")
    radius = np.asarray(radius_m, float)
    if np.any(radius < 0) or not np.all(np.isfinite(radius)):
        raise ValueError("radius_m must be finite and non-negative")
    dp, dv = pos_b - pos_a, vel_b - vel_a
    # |dp + t dv|^2 = r^2  <=>  a t^2 + 2 b t + c = 0
    a = np.sum(dv * dv, axis=-1)
    b = np.sum(dp * dv, axis=-1)
    c = np.sum(dp * dp, axis=-1) - radius ** 2
    disc = b ** 2 - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    hits = (a > 0) & (disc >= 0) & (b < 0) & (t >= 0)
    return np.where(c <= 0, 0.0, np.where(hits, t, np.inf))


def vehicle_discs(xy, size, yaw, per_vehicle: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Centres ``(..., per_vehicle, 2)`` and radius ``(...)`` of the discs that cover each vehicle.

    ``xy`` ``(..., 2)`` is the centre, ``size`` ``(..., >=2)`` its (length, width), ``yaw`` ``(...)``
    its heading. The discs have the half width as radius and are spread evenly along the length,
    the outer ones touching the front and rear.
    """
    integer("per_vehicle", per_vehicle, low=1)
    xy, size, yaw = np.asarray(xy, float), np.asarray(size, float), np.asarray(yaw, float)
    length, width = size[..., 0], size[..., 1]
    radius = width / 2
    reach = np.maximum(length / 2 - radius, 0.0)  # the outer discs' centres from the middle
    steps = np.linspace(-1.0, 1.0, per_vehicle) if per_vehicle > 1 else np.zeros(1)
    heading = np.stack([np.cos(yaw), np.sin(yaw)], axis=-1)
    centres = xy[..., None, :] + (reach[..., None] * steps)[..., None] * heading[..., None, :]
    return centres, radius


def vehicle_ttc(xy_a, vel_a, size_a, yaw_a, xy_b, vel_b, size_b, yaw_b, per_vehicle: int = 3) -> np.ndarray:
    """TTC ``(...)`` of two vehicles as rows of discs (:func:`vehicle_discs`), each vehicle moving
    rigidly with its velocity: the smallest disc-pair TTC."""
    ca, ra = vehicle_discs(xy_a, size_a, yaw_a, per_vehicle)
    cb, rb = vehicle_discs(xy_b, size_b, yaw_b, per_vehicle)
    va, vb = np.asarray(vel_a, float)[..., None, None, :], np.asarray(vel_b, float)[..., None, None, :]
    t = time_to_collision(ca[..., :, None, :], va, cb[..., None, :, :], vb, (ra + rb)[..., None, None])
    return t.min(axis=(-2, -1))


def rectangle_corners(xy, size, yaw) -> np.ndarray:
    """The four ground corners ``(..., 4, 2)`` of each vehicle, counter-clockwise."""
    xy, size, yaw = np.asarray(xy, float), np.asarray(size, float), np.asarray(yaw, float)
    half = np.stack([size[..., 0], size[..., 1]], axis=-1) / 2
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float)
    local = signs * half[..., None, :]
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    return np.stack([c * local[..., 0] - s * local[..., 1], s * local[..., 0] + c * local[..., 1]], axis=-1) + xy[..., None, :]


def _point_segment(p, a, b) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def ground_gaps(xy_a, size_a, yaw_a, xy_b, size_b, yaw_b) -> np.ndarray:
    """Closest distance ``(...)`` in metres between the ground rectangles of two vehicles, 0 where
    they touch or overlap. For boxes that stand on the road this is the closest distance between
    their 3D boxes (:func:`thesislib.traffic.sim.separation.closest_distances`), vectorised."""
    ra, rb = rectangle_corners(xy_a, size_a, yaw_a), rectangle_corners(xy_b, size_b, yaw_b)
    ra, rb = np.broadcast_arrays(ra, rb)
    edges = lambda r: (r, np.roll(r, -1, axis=-2))
    best = np.full(ra.shape[:-2], np.inf)
    for points, (start, end) in ((ra, edges(rb)), (rb, edges(ra))):  # every corner against every edge
        d = _point_segment(points[..., :, None, :], start[..., None, :, :], end[..., None, :, :])
        best = np.minimum(best, d.min(axis=(-2, -1)))
    # separating axes: the rectangles overlap when no edge normal of either separates them
    overlap = np.ones(ra.shape[:-2], bool)
    for r in (ra, rb):
        for k in range(2):
            axis = r[..., k + 1, :] - r[..., k, :]
            normal = np.stack([-axis[..., 1], axis[..., 0]], -1)[..., None, :]
            pa, pb = np.sum(ra * normal, -1), np.sum(rb * normal, -1)
            overlap &= (pa.max(-1) >= pb.min(-1)) & (pb.max(-1) >= pa.min(-1))
    return np.where(overlap, 0.0, best)


def point_in_rectangle(point, xy, size, yaw) -> np.ndarray:
    """Whether ``point`` ``(..., 2)`` lies on the ground rectangle of a vehicle (``(...)`` bool)."""
    d = np.asarray(point, float) - np.asarray(xy, float)
    yaw = np.asarray(yaw, float)
    along = d[..., 0] * np.cos(yaw) + d[..., 1] * np.sin(yaw)
    across = -d[..., 0] * np.sin(yaw) + d[..., 1] * np.cos(yaw)
    size = np.asarray(size, float)
    return (np.abs(along) <= size[..., 0] / 2) & (np.abs(across) <= size[..., 1] / 2)


def post_encroachment_time(times, on_point_a, on_point_b) -> float:
    """PET in seconds at one conflict point, from whether each vehicle covers the point at each time.

    ``times`` ``(T,)`` increasing; ``on_point_a``, ``on_point_b`` ``(T,)`` bool. The first vehicle
    to reach the point is the one that leaves it first; PET is the time from its last sample on
    the point to the second vehicle's first sample on it (``0`` when both cover it at one time,
    ``nan`` when one of them never reaches it).
    """
    times = np.asarray(times, float)
    a, b = np.asarray(on_point_a, bool), np.asarray(on_point_b, bool)
    if times.ndim != 1 or a.shape != times.shape or b.shape != times.shape:
        raise ValueError(f"times, on_point_a and on_point_b must have one shape (T,), got {times.shape}, {a.shape}, {b.shape}")
    if np.any(np.diff(times) <= 0):
        raise ValueError("times must increase")
    if not a.any() or not b.any():
        return float("nan")
    if np.any(a & b):
        return 0.0
    first, second = (a, b) if np.flatnonzero(a)[0] < np.flatnonzero(b)[0] else (b, a)
    return float(times[np.flatnonzero(second)[0]] - times[np.flatnonzero(first)[-1]])


def extract_events(values, times, on: float, off: float | None = None, min_duration_s: float = 0.0,
                   max_gap_s: float = 0.0) -> list[tuple[float, float, float]]:
    """Intervals where a series stays low: ``[(start_s, end_s, time_of_minimum_s), ...]``.

    An event starts when ``values`` falls below ``on`` and ends when it rises above ``off``
    (``off >= on``, the hysteresis that keeps a noisy series from flickering in and out; ``None``
    means ``on``). Missing samples (``nan``) shorter than ``max_gap_s`` are bridged, longer ones end
    the event; events shorter than ``min_duration_s`` (end minus start) are dropped.
    """
    values, times = np.asarray(values, float), np.asarray(times, float)
    if values.shape != times.shape or values.ndim != 1:
        raise ValueError(f"values and times must have one shape (T,), got {values.shape} and {times.shape}")
    found = grouped_events(values, times, np.zeros(len(values), np.int64), on, off, min_duration_s, max_gap_s)
    return [(float(a), float(b), float(c)) for a, b, c in zip(found["start"], found["end"], found["t_min"])]


def grouped_events(values, times, groups, on: float, off: float | None = None, min_duration_s: float = 0.0,
                   max_gap_s: float = 0.0, step_s: float | None = None) -> dict[str, np.ndarray]:
    """:func:`extract_events` of many series at once: ``groups`` ``(T,)`` labels each sample's
    series (each series contiguous, its ``times`` increasing). Returns arrays, one row per event
    in order of its first sample: ``group``, ``start``, ``end``, ``t_min`` (seconds) and
    ``index_min`` (the sample of the minimum, the first one where it is reached).

    The rule read as segments: an event can only continue through samples at or below ``off``, so
    the samples above ``off``, the missing samples more than ``max_gap_s`` after the last sample
    seen, and the starts of series cut a series into segments; a segment holds an event when one
    of its samples is below ``on``, from the first such sample to the segment's last sample seen.

    ``step_s``, the time between frames, is for series that leave missing frames out instead of
    holding ``nan`` there (the estimators' track pairs): two samples further apart than
    ``max_gap_s + step_s`` then cut as the missing samples between them would.
    """
    v, t, g = np.asarray(values, float), np.asarray(times, float), np.asarray(groups)
    off = on if off is None else off
    if not (v.shape == t.shape == g.shape and v.ndim == 1):
        raise ValueError(f"values, times and groups must have one shape (T,), got {v.shape}, {t.shape}, {g.shape}")
    if not off >= on:
        raise ValueError(f"off must be at least on, got on={on!r}, off={off!r}")
    for name, value in (("min_duration_s", min_duration_s), ("max_gap_s", max_gap_s)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a non-negative number, got {value!r}")
    empty = {"group": g[:0], "start": np.zeros(0), "end": np.zeros(0), "t_min": np.zeros(0),
             "index_min": np.zeros(0, np.int64)}
    if not len(v):
        return empty
    seen = ~np.isnan(v)
    index = np.arange(len(v))
    first = np.concatenate([[True], g[1:] != g[:-1]])
    last_seen = np.maximum.accumulate(np.where(seen | first, index, 0))  # the sample seen last, or the series' start
    prior = np.concatenate([[0], last_seen[:-1]])
    gap = ~seen & ~first & seen[prior] & (g[prior] == g) & (t - t[prior] > max_gap_s + 1e-9)
    if step_s is not None:  # frames left out: a jump between two samples seen is a gap too
        gap |= seen & ~first & seen[prior] & (g[prior] == g) & (t - t[prior] > max_gap_s + step_s + 1e-9)
    cut = first | (seen & (v > off)) | gap
    segment = np.cumsum(cut) - 1
    inside = seen & (v <= off)
    trigger = np.flatnonzero(seen & (v < on))
    if not len(trigger):
        return empty
    seg_of = segment[trigger]
    starts = trigger[np.concatenate([[True], seg_of[1:] != seg_of[:-1]])]  # the first trigger of each segment
    segs = segment[starts]
    ends = np.zeros(segment[-1] + 1, np.int64)
    np.maximum.at(ends, segment[inside], index[inside])
    ends = ends[segs]
    keep = t[ends] - t[starts] >= min_duration_s - 1e-9
    starts, ends = starts[keep], ends[keep]
    if not len(starts):
        return empty
    owner = np.full(len(v), -1)  # each sample's event, between its start and end
    marks = np.zeros(len(v) + 1, np.int64)
    np.add.at(marks, starts, 1)
    np.add.at(marks, ends + 1, -1)
    covered = np.cumsum(marks[:-1]) > 0
    owner[covered] = np.searchsorted(starts, index[covered], side="right") - 1
    candidates = np.flatnonzero(covered & inside)
    order = np.lexsort((candidates, v[candidates], owner[candidates]))
    ranked = candidates[order]
    lowest = ranked[np.concatenate([[True], owner[ranked][1:] != owner[ranked][:-1]])]
    return {"group": g[starts], "start": t[starts], "end": t[ends], "t_min": t[lowest], "index_min": lowest}


@dataclass(frozen=True)
class EventRule:
    """The one rule that cuts a TTC series into close calls, for the truth and every estimator
    alike: an event starts when TTC falls below the threshold, ends when it rises above
    ``hysteresis`` times the threshold, bridges missing samples shorter than ``max_gap_s`` and
    lasts at least ``min_duration_s``. Cut differently, one estimated event over two true fragments
    of one close call would score a hit and a miss, so that even the oracle would pay."""

    hysteresis: float = 1.2
    min_duration_s: float = 0.2
    max_gap_s: float = 0.5

    def __post_init__(self):
        if not (np.isfinite(self.hysteresis) and self.hysteresis >= 1):
            raise ValueError(f"hysteresis must be a number >= 1, got {self.hysteresis!r}")
        for name in ("min_duration_s", "max_gap_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {value!r}")

    def events(self, ttc, times, threshold_s: float) -> list[tuple[float, float, float]]:
        """``[(start_s, end_s, time_of_smallest_ttc_s), ...]`` of a TTC series at ``threshold_s``."""
        return extract_events(ttc, times, threshold_s, self.hysteresis * threshold_s, self.min_duration_s,
                              self.max_gap_s)

    def grouped(self, ttc, times, groups, threshold_s: float, step_s: float | None = None) -> dict[str, np.ndarray]:
        """The events of many TTC series at once (:func:`grouped_events`; ``step_s`` for series
        that leave missing frames out)."""
        return grouped_events(ttc, times, groups, threshold_s, self.hysteresis * threshold_s, self.min_duration_s,
                              self.max_gap_s, step_s)


EVENT_RULE = EventRule()


def causal_line(values, times, window_s: float, groups=None) -> tuple[np.ndarray, np.ndarray]:
    """Level and slope ``(T,)`` at each sample of the least-squares line through the samples of the
    last ``window_s`` seconds (nothing after the sample is used; ``nan`` samples are skipped, and
    give ``nan``, as do samples with fewer than two in their window).

    With ``groups`` ``(T,)`` (labels, each group's samples contiguous) every group is a series of
    its own, so that one call smooths the series of every track pair of a sequence; ``times``
    must increase within each group. The sums of a window are taken lag by lag in times relative
    to the sample (no running sums over the whole array, whose rounding would grow with it).
    """
    d, t = np.asarray(values, float), np.asarray(times, float)
    g = np.zeros(len(d), np.int64) if groups is None else np.asarray(groups)
    if not (d.shape == t.shape == g.shape and d.ndim == 1):
        raise ValueError(f"values, times and groups must have one shape (T,), got {d.shape}, {t.shape}, {g.shape}")
    ok = ~np.isnan(d)
    ti, di, gi = t[ok], d[ok], g[ok]
    n, sd = np.ones(len(ti)), di.copy()
    su, suu, sud = np.zeros(len(ti)), np.zeros(len(ti)), np.zeros(len(ti))
    for k in range(1, len(ti)):  # lag k: the sample k places back, while one of them is in its window
        u = ti[:-k] - ti[k:]
        within = (gi[:-k] == gi[k:]) & (u >= -window_s - 1e-9)
        if not within.any():
            break
        u, v = np.where(within, u, 0.0), np.where(within, di[:-k], 0.0)
        n[k:] += within
        su[k:] += u
        sd[k:] += v
        suu[k:] += u * u
        sud[k:] += u * v
    mt, md = su / n, sd / n
    var, cov = suu / n - mt ** 2, sud / n - mt * md
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = np.where((n >= 2) & (var > 1e-12), cov / var, np.nan)
    smoothed, rate = np.full(len(d), np.nan), np.full(len(d), np.nan)
    smoothed[ok], rate[ok] = np.where(np.isnan(slope), np.nan, md - slope * mt), slope
    return smoothed, rate


def ttc_from_distance(distance, times, window_s: float = 0.5, groups=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The smoothed distance, its rate and the TTC ``distance / closing speed`` of a distance series.

    Each sample's distance and rate come from a least-squares line through the samples of the last
    ``window_s`` seconds (causal: nothing after the sample is used; ``nan`` samples are skipped).
    TTC is ``inf`` where the pair is not closing. Works in any unit of distance (metres, pixels).
    Returns ``(smoothed, rate, ttc)``, each ``(T,)``, ``nan`` where fewer than two samples lie in
    the window. ``groups`` makes each group its own series (:func:`causal_line`).
    """
    d, t = np.asarray(distance, float), np.asarray(times, float)
    if d.shape != t.shape or d.ndim != 1:
        raise ValueError(f"distance and times must have one shape (T,), got {d.shape} and {t.shape}")
    if not (np.isfinite(window_s) and window_s > 0):
        raise ValueError(f"window_s must be a positive number of seconds, got {window_s!r}")
    smoothed, rate = causal_line(d, t, window_s, groups)
    with np.errstate(invalid="ignore", divide="ignore"):
        ttc = np.where(rate < 0, np.maximum(smoothed, 0.0) / -rate, np.inf)
    ttc = np.where(np.isnan(smoothed), np.nan, ttc)
    return smoothed, rate, ttc


def ground_homography(camera, points_xy=None):
    """The 3x3 homography from rectilinear pixels to ground coordinates ``(x, y)`` (metres) of a
    camera, fitted by OpenCV from four ground points and their pixels, as one calibrates a real
    camera from four marks on the road (``points_xy`` ``(4, 2)``; default: the corners of a 16 m
    square in front of the camera). Exact for points on the ground, whatever the points used."""
    import cv2

    if points_xy is None:
        forward = camera.rotation[0][:2] / np.linalg.norm(camera.rotation[0][:2])
        side = np.array([forward[1], -forward[0]])
        base = camera.position[:2] + 14.0 * forward
        points_xy = np.array([base + a * 8.0 * side + b * 8.0 * forward for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    points_xy = np.asarray(points_xy, float)
    pixels = camera.project(np.column_stack([points_xy, np.zeros(len(points_xy))]))
    if points_xy.shape != (4, 2) or not np.all(np.isfinite(pixels)):
        raise ValueError("points_xy must be four ground points (4, 2) in front of the camera")
    return cv2.getPerspectiveTransform(pixels.astype(np.float32), points_xy.astype(np.float32))


def pixels_to_ground(homography, pixels) -> np.ndarray:
    """Ground points ``(..., 2)`` of pixels ``(..., 2)`` under a :func:`ground_homography`."""
    import cv2

    pixels = np.asarray(pixels, float)
    flat = cv2.perspectiveTransform(pixels.reshape(-1, 1, 2).astype(np.float64), np.asarray(homography, float))
    return flat.reshape(pixels.shape)


def box_gap_px(boxes_a, boxes_b) -> np.ndarray:
    """Gap ``(...)`` in pixels between axis-aligned image boxes ``(..., 4)`` (0 where they overlap)."""
    a, b = np.asarray(boxes_a, float), np.asarray(boxes_b, float)
    dx = np.maximum(0.0, np.maximum(a[..., 0], b[..., 0]) - np.minimum(a[..., 2], b[..., 2]))
    dy = np.maximum(0.0, np.maximum(a[..., 1], b[..., 1]) - np.minimum(a[..., 3], b[..., 3]))
    return np.hypot(dx, dy)
