"""Traffic through the simulated crossing over time: turning movements, yielding and close calls
(beyond the thesis, notebook 08).

The intersection is that of :mod:`thesislib.traffic.sim.scene`: two four-lane roads, driving on the
right. Sixteen **paths** cross it: from each of the four approaches, through on either lane, left
from the inner lane and right from the outer one; a turn is a quadratic Bézier curve between the
two lanes' centre lines (right turns start 4 m before the crossing, for a radius a car can drive).

Vehicles arrive on each approach lane as a Poisson process and drive by the **intelligent driver
model** (IDM, {cite}`treiber2000idm`): acceleration ``a (1 - (v / v0)^4 - (s* / s)^2)`` with the
desired gap ``s* = s0 + v T + v dv / (2 sqrt(a b))`` behind whatever lies ahead in its lane
corridor (a vehicle, or the stop line while it yields), its desired speed capped on the curves.
Each driver draws a time headway ``T`` and a **critical gap**: approaching the crossing, a
vehicle waits while a conflicting vehicle (two paths conflict when they pass within 2 m of each
other inside the crossing) is inside the crossing, or when a conflicting vehicle with the right of
way (the east-west road over the north-south one, through and right turns over opposing left
turns, then the earlier arrival) will reach the crossing less than its critical gap after it.
A share ``risky_rate`` of drivers take short headways and accept gaps of well under two seconds:
the close calls come from them, at a rate the parameter controls, and nothing else is staged.

:func:`simulate_traffic` returns a :class:`Traffic`: every vehicle's ground-plane trajectory at
``rate_hz`` with its size, kind and path; the cameras and the safety measures take it from there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...arguments import integer, number
from .scene import HALF_ROAD_M, INTERSECTION, LANE_WIDTH_M, VEHICLE_KINDS

MOVEMENTS = ("through", "left", "right")
APPROACH_NAMES = ("from west", "from east", "from south", "from north")
APPROACHES = (np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, -1.0]))
REACH_M = 60.0  # paths start and end this far from the centre
CURVE_SPEED = {"through": np.inf, "left": 7.0, "right": 5.0}  # m/s on the curves
STEP_M = 0.2  # spacing of a path's sample points


@dataclass(frozen=True)
class Path:
    approach: int
    movement: str
    points: np.ndarray  # (M, 2) every STEP_M metres
    arc: np.ndarray  # (M,) arc length
    enter_s: float  # arc length where the path enters the crossing
    leave_s: float  # ... and leaves it
    curve: tuple[float, float]  # arc lengths of the turn

    @property
    def minor(self) -> bool:
        return self.approach >= 2  # the north-south road yields

    def at(self, s):
        """Positions ``(..., 2)`` and headings ``(...)`` at arc lengths ``s``."""
        s = np.clip(np.asarray(s, float), 0.0, self.arc[-1])
        x = np.interp(s, self.arc, self.points[:, 0])
        y = np.interp(s, self.arc, self.points[:, 1])
        ahead = np.clip(s + 0.5, 0, self.arc[-1])
        behind = np.clip(s - 0.5, 0, self.arc[-1])
        dx = np.interp(ahead, self.arc, self.points[:, 0]) - np.interp(behind, self.arc, self.points[:, 0])
        dy = np.interp(ahead, self.arc, self.points[:, 1]) - np.interp(behind, self.arc, self.points[:, 1])
        return np.stack([x, y], axis=-1), np.arctan2(dy, dx)


class PathTable:
    """Many vehicles' positions on their paths in one call: the paths' samples laid end to end on
    one axis of arc length, each path at an offset (a power of two) past the others' ends, so one
    ``np.interp`` serves every vehicle; arc lengths are clipped to their own path, as in
    :meth:`Path.at`, whose numbers it gives up to rounding (the test compares them)."""

    def __init__(self, paths: list[Path]):
        span = 2.0 ** np.ceil(np.log2(max(p.arc[-1] for p in paths) + 2.0))
        self.offset = np.arange(len(paths)) * span
        self.length = np.array([p.arc[-1] for p in paths])
        self.arc = np.concatenate([p.arc + o for p, o in zip(paths, self.offset)])
        self.x = np.concatenate([p.points[:, 0] for p in paths])
        self.y = np.concatenate([p.points[:, 1] for p in paths])

    def at(self, path, s) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``(n, 2)`` and headings ``(n,)`` at arc lengths ``s`` ``(n,)`` along paths ``path`` ``(n,)``."""
        path, s = np.asarray(path, np.int64), np.asarray(s, float)
        end, base = self.length[path], self.offset[path]
        s = np.clip(s, 0.0, end)
        along = lambda a: base + np.clip(a, 0.0, end)
        here, ahead, behind = base + s, along(s + 0.5), along(s - 0.5)
        x, y = np.interp(here, self.arc, self.x), np.interp(here, self.arc, self.y)
        dx = np.interp(ahead, self.arc, self.x) - np.interp(behind, self.arc, self.x)
        dy = np.interp(ahead, self.arc, self.y) - np.interp(behind, self.arc, self.y)
        return np.stack([x, y], axis=-1), np.arctan2(dy, dx)


def _right_of(d):
    return np.array([d[1], -d[0]])


def _polyline(*pieces) -> np.ndarray:
    pts = np.concatenate(pieces)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    pts = pts[keep]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    s = np.arange(0.0, arc[-1], STEP_M)
    return np.column_stack([np.interp(s, arc, pts[:, 0]), np.interp(s, arc, pts[:, 1])])


def _inside(points, margin=0.0):
    return np.all(np.abs(points - INTERSECTION) < HALF_ROAD_M + margin, axis=-1)


def make_paths() -> list[Path]:
    """The sixteen paths through the crossing (four per approach)."""
    paths = []
    inner, outer = LANE_WIDTH_M / 2, 1.5 * LANE_WIDTH_M
    for k, d in enumerate(APPROACHES):
        n = _right_of(d)
        start = lambda o: INTERSECTION + o * n - REACH_M * d
        line = lambda a, b: np.linspace(a, b, max(2, int(np.linalg.norm(b - a) / 0.5)))
        specs = [("through", inner, d), ("through", outer, d), ("left", inner, -n), ("right", outer, n)]
        for movement, offset, exit_dir in specs:
            exit_n = _right_of(exit_dir)
            if movement == "through":
                pts = _polyline(line(start(offset), INTERSECTION + offset * n + REACH_M * d))
            else:
                lead = 4.0 if movement == "right" else 0.0
                p0 = INTERSECTION + offset * n - (HALF_ROAD_M + lead) * d
                p1 = INTERSECTION + offset * exit_n + (HALF_ROAD_M + lead) * exit_dir
                # the two centre lines cross at the control point
                control = INTERSECTION + offset * n + np.dot(offset * exit_n, d) * d
                u = np.linspace(0, 1, 60)[:, None]
                bezier = (1 - u) ** 2 * p0 + 2 * u * (1 - u) * control + u ** 2 * p1
                pts = _polyline(line(start(offset), p0), bezier, line(p1, INTERSECTION + offset * exit_n + REACH_M * exit_dir))
            arc = np.arange(len(pts)) * STEP_M
            inside = np.flatnonzero(_inside(pts))
            curve = (0.0, 0.0)
            if movement != "through":
                c0 = float(np.linalg.norm(p0 - start(offset)))
                curve = (c0, c0 + float(np.sum(np.linalg.norm(np.diff(bezier, axis=0), axis=1))))
            paths.append(Path(k, movement, pts, arc, float(arc[inside[0]]), float(arc[inside[-1]]), curve))
    return paths


def conflict_matrix(paths: list[Path], within_m: float = 2.0) -> np.ndarray:
    """``(P, P)`` bool: paths from different approaches that pass within ``within_m`` of each other
    inside the crossing."""
    n = len(paths)
    out = np.zeros((n, n), bool)
    for i in range(n):
        for j in range(i + 1, n):
            if paths[i].approach == paths[j].approach:
                continue
            a = paths[i].points[_inside(paths[i].points, 1.0)]
            b = paths[j].points[_inside(paths[j].points, 1.0)]
            gap = np.min(np.linalg.norm(a[:, None] - b[None], axis=-1))
            out[i, j] = out[j, i] = gap < within_m
    return out


def conflict_arcs(paths: list[Path]) -> np.ndarray:
    """``(P, P)``: the arc length along path ``i`` of its closest approach to path ``j`` inside the
    crossing (where a vehicle on ``i`` meets one on ``j``)."""
    n = len(paths)
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i != j:
                inside = np.flatnonzero(_inside(paths[i].points, 1.0))
                d = np.linalg.norm(paths[i].points[inside][:, None] - paths[j].points[None], axis=-1).min(axis=1)
                out[i, j] = paths[i].arc[inside[np.argmin(d)]]
    return out


def crossing_points(paths: list[Path], conflicts: np.ndarray, min_angle_deg: float = 30.0) -> dict:
    """``{(i, j): point}`` for conflicting paths ``i < j`` that cross at an angle of at least
    ``min_angle_deg`` (crossing conflicts, where PET is defined; merges are left out)."""
    out = {}
    for i, j in zip(*np.nonzero(np.triu(conflicts))):
        a, b = paths[i], paths[j]
        d = np.linalg.norm(a.points[:, None] - b.points[None], axis=-1)
        ia, ib = np.unravel_index(np.argmin(d), d.shape)
        _, ha = a.at(a.arc[ia])
        _, hb = b.at(b.arc[ib])
        angle = np.degrees(np.abs(np.angle(np.exp(1j * (ha - hb)))))
        if min_angle_deg <= angle <= 180 - min_angle_deg:
            out[(int(i), int(j))] = (a.points[ia] + b.points[ib]) / 2
    return out


_CROSSINGS: dict[bytes, dict] = {}


def path_crossings(paths: list[Path]) -> dict:
    """:func:`crossing_points` of the paths' :func:`conflict_matrix`, computed once for each set of
    paths (every sequence loads the same sixteen; keyed by their points, so it is never stale)."""
    key = b"".join(np.ascontiguousarray(p.points).tobytes() for p in paths)
    if key not in _CROSSINGS:
        _CROSSINGS[key] = crossing_points(paths, conflict_matrix(paths))
    return _CROSSINGS[key]


@dataclass
class Traffic:
    """Ground-plane trajectories of every vehicle of one simulated stretch of time.

    ``times`` ``(T,)`` seconds; ``present`` ``(T, N)``; ``xy`` ``(T, N, 2)`` centres (metres; NaN
    when absent); ``yaw`` and ``speed`` ``(T, N)``; ``size`` ``(N, 3)`` (length, width, height);
    ``kind`` ``(N,)`` indices into :data:`VEHICLE_KINDS`; ``path`` ``(N,)`` indices into ``paths``;
    ``risky`` ``(N,)`` the drivers who accept short gaps.
    """

    seed: int
    times: np.ndarray
    present: np.ndarray
    xy: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    size: np.ndarray
    kind: np.ndarray
    path: np.ndarray
    risky: np.ndarray
    paths: list

    @property
    def velocity(self) -> np.ndarray:
        """``(T, N, 2)`` metres per second along each vehicle's heading."""
        return self.speed[..., None] * np.stack([np.cos(self.yaw), np.sin(self.yaw)], axis=-1)


def simulate_traffic(seed: int, seconds: float = 60.0, rate_hz: float = 10.0, flow_per_lane_h: float = 300.0,
                     minor_flow_share: float = 0.6, risky_rate: float = 0.3, turn_share: float = 0.3,
                     warm_up_s: float = 30.0) -> Traffic:
    """Simulate ``seconds`` of traffic (after ``warm_up_s`` of filling the roads) at ``rate_hz``.

    ``flow_per_lane_h`` vehicles per hour arrive on each approach lane of the east-west road and
    ``minor_flow_share`` times as many on the north-south road's; a share
    ``turn_share`` of them turns (left from the inner lane, right from the outer one) and a share
    ``risky_rate`` of drivers accept short gaps and headways. The same arguments give the same
    trajectories, bit for bit.
    """
    integer("seed", seed, 0, 2 ** 63 - 1)
    number("seconds", seconds, 0.1, 36_000)
    number("rate_hz", rate_hz, 1, 100)
    number("flow_per_lane_h", flow_per_lane_h, 0, 1500)
    number("minor_flow_share", minor_flow_share, 0, 1)
    number("risky_rate", risky_rate, 0, 1)
    number("turn_share", turn_share, 0, 1)
    number("warm_up_s", warm_up_s, 0, 3600)
    rng = np.random.default_rng([int(seed), 80])
    paths = make_paths()
    conflicts, meet = conflict_matrix(paths), conflict_arcs(paths)
    table = PathTable(paths)
    dt = 1.0 / rate_hz
    n_warm, n_rec = int(round(warm_up_s * rate_hz)), int(round(seconds * rate_hz))
    steps = n_warm + n_rec
    kinds = list(VEHICLE_KINDS)
    shares = np.array([v[3] for v in VEHICLE_KINDS.values()])
    lanes = [(k, lane) for k in range(4) for lane in ("inner", "outer")]
    choices = {}  # (approach, lane): (through path, turning path)
    for k in range(4):
        choices[(k, "inner")], choices[(k, "outer")] = (4 * k, 4 * k + 2), (4 * k + 1, 4 * k + 3)
    # arrivals: per lane a Poisson process over the whole run
    arrivals = []
    for k, lane in lanes:
        flow = flow_per_lane_h * (minor_flow_share if k >= 2 else 1.0)
        t = rng.exponential(3600.0 / flow) if flow > 0 else np.inf
        while t < steps * dt:
            through, turn = choices[(k, lane)]
            arrivals.append((t, through if rng.random() >= turn_share else turn))
            t += rng.exponential(3600.0 / flow)
    arrivals.sort(key=lambda a: a[0])
    n = len(arrivals)
    kind = np.array([kinds.index(str(rng.choice(kinds, p=shares / shares.sum()))) for _ in range(n)], dtype=np.int64)
    heavy = np.isin(kind, [kinds.index("bus"), kinds.index("truck")])
    for i, (t, p) in enumerate(arrivals):  # buses and trucks go through (their turns would sweep the other lanes)
        if heavy[i] and p % 4 >= 2:
            arrivals[i] = (t, p - 2)
    size = np.zeros((n, 3))
    for i, k in enumerate(kind):
        (l0, l1), (w0, w1), (h0, h1), _ = VEHICLE_KINDS[kinds[k]]
        size[i] = rng.uniform(l0, l1), rng.uniform(w0, w1), rng.uniform(h0, h1)
    risky = rng.random(n) < risky_rate
    headway = np.where(risky, rng.uniform(0.4, 0.8, n), rng.uniform(1.0, 2.0, n))
    gap = np.where(risky, rng.uniform(0.5, 2.0, n), rng.uniform(3.5, 6.0, n))
    v0 = rng.uniform(9.0, 14.0, n)
    accel = np.where(heavy, 1.0, 1.6)
    comfort, s0, hard = 2.0, 2.0, 8.0
    path_of = np.array([p for _, p in arrivals], dtype=np.int64)
    due = np.array([t for t, _ in arrivals])

    s = np.zeros(n)  # arc length along the path
    v = np.zeros(n)
    state = np.zeros(n, np.int8)  # 0 waiting to arrive, 1 on the road, 2 gone
    committed = np.zeros(n, bool)
    xy_all = np.full((n_rec, n, 2), np.nan)
    yaw_all = np.full((n_rec, n), np.nan)
    speed_all = np.full((n_rec, n), np.nan)
    enter = np.array([paths[p].enter_s for p in path_of])
    leave = np.array([paths[p].leave_s for p in path_of])
    length = np.array([paths[p].arc[-1] for p in path_of])
    approach = np.array([paths[p].approach for p in path_of])
    minor = approach >= 2
    left = np.array([paths[p].movement == "left" for p in path_of])
    for step in range(steps):
        now = step * dt
        # arrivals enter at the start of their path when the first 12 m of it are clear
        for i in np.flatnonzero((state == 0) & (due <= now)):
            same = np.flatnonzero((state == 1) & (approach == approach[i]))
            lane_clear = all(not (np.linalg.norm(paths[path_of[j]].at(s[j])[0] - paths[path_of[i]].points[0]) < 12.0
                                  + size[j, 0] / 2) for j in same)
            if lane_clear:
                state[i], s[i], v[i] = 1, 0.0, v0[i] * 0.8
        on = np.flatnonzero(state == 1)
        if len(on):
            pos, head = table.at(path_of[on], s[on])
            h = np.stack([np.cos(head), np.sin(head)], axis=1)
            rel = pos[None, :, :] - pos[:, None, :]  # [i, j]: j relative to i
            along = np.einsum("ijc,ic->ij", rel, h)
            across = np.abs(rel[..., 0] * h[:, None, 1] - rel[..., 1] * h[:, None, 0])
            half_w = size[on, 1] / 2
            ahead = (along > 0) & (along < 80) & (across < half_w[:, None] + half_w[None, :] + 0.3)
            np.fill_diagonal(ahead, False)
            bumper = along - (size[on, 0][:, None] + size[on, 0][None, :]) / 2
            gap_to = np.where(ahead, bumper, np.inf)
            lead = np.argmin(gap_to, axis=1)
            gap_m = gap_to[np.arange(len(on)), lead]
            lead_v = np.where(np.isfinite(gap_m), v[on][lead] * np.cos(head[lead] - head), 0.0)
            # yielding at the crossing: a virtual standing vehicle at the stop line
            t_arrive = (enter[on] - s[on]) / np.maximum(v[on], 2.0)
            before = s[on] < enter[on]
            inside = (s[on] >= enter[on]) & (s[on] <= leave[on] + size[on, 0])
            stop_gap = enter[on] - s[on] - size[on, 0] / 2 - 1.0
            for k, i in enumerate(on):
                if not before[k] or committed[i] or enter[i] - s[i] > 45.0:
                    continue
                if stop_gap[k] < v[i] ** 2 / (2 * 6.0):  # cannot stop before the line any more: go
                    committed[i] = True
                    continue
                must_wait = False
                for m, j in enumerate(on):
                    if j == i or not conflicts[path_of[i], path_of[j]]:
                        continue
                    meet_j = meet[path_of[j], path_of[i]]
                    if s[j] > meet_j + size[j, 0] / 2 + 1.0:  # j is past the place where their paths meet
                        continue
                    t_j = (meet_j - s[j]) / max(v[j], 2.0)
                    # a moving driver compares the lag with its own arrival; one at the line, with the critical gap alone
                    t_i = (meet[path_of[i], path_of[j]] - s[i]) / v[i] if v[i] > 3.0 else 0.0
                    in_box = s[j] >= enter[j]
                    prior = (minor[j], left[j], j) < (minor[i], left[i], i)
                    if (in_box and not risky[i]) or (prior and t_j < t_i + gap[i] and t_j < 15.0):
                        must_wait = True
                        break
                if must_wait and stop_gap[k] < gap_m[k]:
                    gap_m[k], lead_v[k] = max(stop_gap[k], 0.1), 0.0
            # curve speed: the desired speed drops to the curve's near it
            cap = np.array([CURVE_SPEED[paths[path_of[i]].movement] for i in on])
            c0, c1 = np.array([paths[path_of[i]].curve for i in on]).T
            near_curve = (s[on] > c0 - 20.0) & (s[on] < c1)
            desired = np.where(near_curve, np.minimum(v0[on], cap), v0[on])
            vi = v[on]
            s_star = s0 + np.maximum(0.0, vi * headway[on] + vi * (vi - lead_v) / (2 * np.sqrt(accel[on] * comfort)))
            with np.errstate(divide="ignore"):
                interaction = np.where(np.isfinite(gap_m), (s_star / np.maximum(gap_m, 0.1)) ** 2, 0.0)
            a = accel[on] * (1 - (vi / desired) ** 4 - interaction)
            a = np.clip(a, -hard, accel[on])
            new_v = np.maximum(vi + a * dt, 0.0)
            s[on] += (vi + new_v) / 2 * dt
            v[on] = new_v
            state[on[s[on] >= length[on] - 0.5]] = 2
        if step >= n_warm:
            r = step - n_warm
            road = np.flatnonzero(state == 1)
            xy_all[r, road], yaw_all[r, road] = table.at(path_of[road], s[road])
            speed_all[r, road] = v[road]
    seen = np.flatnonzero(~np.all(np.isnan(yaw_all), axis=0))  # the vehicles on the road while recording
    return Traffic(seed=int(seed), times=np.arange(n_rec) * dt, present=~np.isnan(yaw_all[:, seen]), xy=xy_all[:, seen],
                   yaw=yaw_all[:, seen], speed=speed_all[:, seen], size=size[seen], kind=kind[seen], path=path_of[seen],
                   risky=risky[seen], paths=paths)
