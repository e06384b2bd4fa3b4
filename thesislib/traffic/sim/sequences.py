"""Sequences of the simulated crossing seen by the corner camera, with their close calls
(beyond the thesis, notebook 08).

:func:`observe` puts the trajectories of :func:`thesislib.traffic.sim.movements.simulate_traffic`
into the PyBullet world of :mod:`thesislib.traffic.sim.scene` (buildings, poles, trees) and decides,
frame by frame, which vehicles the camera sees: a vehicle is detected when its centre is within
``max_distance_m`` of the camera (the thesis: 30 m) and at least ``min_visible`` of 14 points
inside its box (its shrunk corners, face centres and centre) are in the image and reached by a
ray from the camera before anything else (``rayTestBatch``: no rendering, so hundreds of frames
take seconds). Its box is the thesis's, around the projected 3D corners, clipped to the image.

:func:`pair_truth` gives every pair of vehicles on the road together its ground-truth TTC
(:func:`thesislib.traffic.safety.vehicle_ttc`) and closest distance per frame;
:func:`true_events` cuts the TTC series into close calls, each with its place, its smallest TTC
and distance and, for paths that cross, its PET.

:func:`generate_sequences` caches sequences as shards (one per sequence) like the other data sets.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from importlib import metadata
from pathlib import Path

import numpy as np
from ...simulator import pybullet as pb

from ...arguments import integer
from ... import shards
from ...camera import WideAngleCamera, box_corners
from ...codehash import source_digest
from ...results import atomic_write_npz, atomic_write_text, repo_root
from .boxes import corner_box
from .movements import Traffic, path_crossings, simulate_traffic
from ..safety import (EVENT_RULE, SSAM_TTC_S, EventRule, ground_gaps, point_in_rectangle, post_encroachment_time,
                      vehicle_ttc)
from .scene import build_world, intersection_camera

_SHRINK = 0.8  # sample points on the corners of the box shrunk by this factor (rays to the very corner graze)


def _sample_points(centre, size, yaw) -> np.ndarray:
    """The 14 points ``(n, 14, 3)`` of each of ``n`` vehicles that rays test (the module's doc)."""
    corners = box_corners(centre, size * _SHRINK, yaw)
    faces = box_corners(centre, size * np.array([_SHRINK, 0, 0]), yaw)[:, [0, 4]]  # rear and front faces' centres
    sides = box_corners(centre, size * np.array([0, _SHRINK, 0]), yaw)[:, [0, 2]]
    top = centre + size[:, 2:] * np.array([0, 0, _SHRINK / 2])
    return np.concatenate([corners, faces, sides, top[:, None], centre[:, None]], axis=1)


def observe(traffic: Traffic, camera: WideAngleCamera | None = None, max_distance_m: float = 30.0,
            min_visible: float = 0.25) -> dict[str, np.ndarray]:
    """The detections of every frame: rows of ``frame``, ``vehicle`` (index into the traffic's
    vehicles), ``box`` ``(K, 4)`` in pixels, ``visible`` (share of sample points seen) and the
    ground truth ``centroid`` ``(K, 3)``, ``size`` ``(K, 3)``, ``yaw``."""
    camera = camera or intersection_camera()
    if not (isinstance(max_distance_m, (int, float)) and max_distance_m > 0):
        raise ValueError(f"max_distance_m must be a positive number, got {max_distance_m!r}")
    if not 0 < min_visible <= 1:
        raise ValueError(f"min_visible must be in (0, 1], got {min_visible!r}")
    client = pb.connect(pb.DIRECT)
    rows = {k: [] for k in ("frame", "vehicle", "box", "visible", "centroid", "size", "yaw")}
    try:
        build_world(client, np.random.default_rng([traffic.seed, 7]))
        bodies = []
        for size in traffic.size:
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(size / 2).tolist(), physicsClientId=client)
            bodies.append(pb.createMultiBody(0, shape, basePosition=[0, 0, -100], physicsClientId=client))
        away = {b: False for b in bodies}
        eye = camera.position.tolist()
        for f in range(len(traffic.times)):
            here = np.flatnonzero(traffic.present[f])
            for i, b in enumerate(bodies):
                if traffic.present[f, i]:
                    centre = [*traffic.xy[f, i], traffic.size[i, 2] / 2 + 0.01]
                    pb.resetBasePositionAndOrientation(b, centre, pb.getQuaternionFromEuler([0, 0, traffic.yaw[f, i]]),
                                                       physicsClientId=client)
                    away[b] = False
                elif not away[b]:
                    pb.resetBasePositionAndOrientation(b, [0, 0, -100 - i], [0, 0, 0, 1], physicsClientId=client)
                    away[b] = True
            if not len(here):
                continue
            centres = np.column_stack([traffic.xy[f, here], traffic.size[here, 2] / 2 + 0.01])
            near = np.linalg.norm(centres - camera.position, axis=1) <= max_distance_m
            here, centres = here[near], centres[near]
            if not len(here):
                continue
            points = _sample_points(centres, traffic.size[here], traffic.yaw[f, here])
            pixels = camera.project(points)
            in_image = (np.isfinite(pixels).all(-1) & (pixels[..., 0] >= 0) & (pixels[..., 0] < camera.width)
                        & (pixels[..., 1] >= 0) & (pixels[..., 1] < camera.height))
            hits = pb.rayTestBatch([eye] * points[..., 0].size, points.reshape(-1, 3).tolist(), physicsClientId=client)
            first = np.array([h[0] for h in hits]).reshape(points.shape[:2])
            seen = in_image & (first == np.array([bodies[i] for i in here])[:, None])
            visible = seen.mean(axis=1)
            all_corners = camera.project(box_corners(centres, traffic.size[here], traffic.yaw[f, here]))
            for k, i in enumerate(here):
                corners = all_corners[k]
                if visible[k] < min_visible or not np.all(np.isfinite(corners)):
                    continue
                box = corner_box(corners)
                box = np.clip(box, 0, [camera.width, camera.height, camera.width, camera.height])
                if box[2] - box[0] < 2 or box[3] - box[1] < 2:
                    continue
                for key, value in (("frame", f), ("vehicle", i), ("box", box), ("visible", visible[k]),
                                   ("centroid", centres[k]), ("size", traffic.size[i]), ("yaw", traffic.yaw[f, i])):
                    rows[key].append(value)
    finally:
        pb.disconnect(physicsClientId=client)
    shapes = {"box": (-1, 4), "centroid": (-1, 3), "size": (-1, 3)}
    return {k: np.asarray(v, dtype=np.int64 if k in ("frame", "vehicle") else float).reshape(shapes.get(k, (-1,)))
            for k, v in rows.items()}


def pair_truth(traffic: Traffic) -> dict[str, np.ndarray]:
    """For every pair of vehicles on the road at the same time: ``pairs`` ``(Q, 2)``, and per frame
    ``ttc`` and ``gap`` ``(T, Q)`` (seconds; metres between their ground rectangles), ``nan`` where
    the two are not both present."""
    together = traffic.present.T.astype(np.int64) @ traffic.present.astype(np.int64)
    a, b = np.nonzero(np.triu(together, 1))
    pairs = np.column_stack([a, b]).astype(np.int64)
    both = traffic.present[:, a] & traffic.present[:, b]
    f, q = np.nonzero(both)  # only where both are on the road
    vel, xy, yaw, size = traffic.velocity, traffic.xy, traffic.yaw, traffic.size
    ttc, gap = np.full(both.shape, np.nan), np.full(both.shape, np.nan)
    ia, ib = a[q], b[q]
    ttc[f, q] = vehicle_ttc(xy[f, ia], vel[f, ia], size[ia], yaw[f, ia], xy[f, ib], vel[f, ib], size[ib], yaw[f, ib])
    gap[f, q] = ground_gaps(xy[f, ia], size[ia], yaw[f, ia], xy[f, ib], size[ib], yaw[f, ib])
    return {"pairs": pairs, "ttc": ttc, "gap": gap}


def in_zone(traffic: Traffic, camera: WideAngleCamera, max_distance_m: float) -> np.ndarray:
    """``(T, N)``: vehicles whose centre is within ``max_distance_m`` of the camera (the monitored zone)."""
    centres = np.concatenate([traffic.xy, (traffic.size[:, 2] / 2 + 0.01)[None, :, None].repeat(len(traffic.times), 0)], -1)
    return traffic.present & (np.linalg.norm(np.nan_to_num(centres, nan=1e6) - camera.position, axis=-1) <= max_distance_m)


def true_events(traffic: Traffic, truth: dict, camera: WideAngleCamera | None = None, max_distance_m: float = 30.0,
                ttc_s: float = SSAM_TTC_S, rule: EventRule = EVENT_RULE) -> list[dict]:
    """Ground-truth close calls: intervals where a pair's true TTC is below ``ttc_s``, cut by the same
    ``rule`` as the estimators' events (hysteresis, smallest duration, bridged gaps:
    :data:`thesislib.traffic.safety.EVENT_RULE`), kept when both vehicles are in the monitored zone
    at the event's smallest TTC. Each event: ``a``, ``b`` (vehicles), ``start``, ``end``, ``t_min`` (seconds), ``frame``
    (of ``t_min``), ``ttc_min``, ``gap_min`` (metres), ``xy`` (the midpoint of the two centres at
    ``t_min``), ``pet`` (seconds, at the point where their paths cross; ``nan`` for rear-end and
    merging conflicts), ``kind`` (``crossing``, ``same approach`` or ``merging``)."""
    camera = camera or intersection_camera()
    zone = in_zone(traffic, camera, max_distance_m)
    crossing = path_crossings(traffic.paths)
    times, events = traffic.times, []
    for q, (a, b) in enumerate(truth["pairs"]):
        series = truth["ttc"][:, q]
        if not np.nanmin(np.where(np.isnan(series), np.inf, series)) < ttc_s:
            continue
        for start, end, t_min in rule.events(series, times, ttc_s):
            f = int(np.argmin(np.abs(times - t_min)))
            if not (zone[f, a] and zone[f, b]):
                continue
            inside = (times >= start - 1e-9) & (times <= end + 1e-9)
            pa, pb = int(traffic.path[a]), int(traffic.path[b])
            key = (min(pa, pb), max(pa, pb))
            pet = float("nan")
            if key in crossing:
                point = crossing[key]
                on = [point_in_rectangle(point, np.nan_to_num(traffic.xy[:, v], nan=1e6), traffic.size[v],
                                         np.nan_to_num(traffic.yaw[:, v])) for v in (a, b)]
                pet = post_encroachment_time(times, *on)
            same = traffic.paths[pa].approach == traffic.paths[pb].approach
            events.append({"a": int(a), "b": int(b), "start": float(start), "end": float(end), "t_min": float(t_min),
                           "frame": f, "ttc_min": float(np.nanmin(series[inside])),
                           "gap_min": float(np.nanmin(truth["gap"][inside, q])),
                           "xy": ((traffic.xy[f, a] + traffic.xy[f, b]) / 2).tolist(), "pet": pet,
                           "kind": "crossing" if key in crossing else "same approach" if same else "merging"})
    return events


# --------------------------------------------------------------------------- the cached data set

SEQUENCE_FIELDS = ("times", "present", "xy", "yaw", "speed", "size", "kind", "path", "risky")
DETECTION_FIELDS = ("frame", "vehicle", "box", "visible", "centroid", "size", "yaw")


def default_root() -> Path:
    return repo_root() / "data" / "traffic"


def sequence_settings(seconds: float, camera: WideAngleCamera, max_distance_m: float = 30.0, min_visible: float = 0.25,
                      **traffic_settings) -> dict:
    """What makes a set of sequences, as :func:`sequences_folder` keys it (checked)."""
    if not (isinstance(max_distance_m, (int, float)) and max_distance_m > 0):
        raise ValueError(f"max_distance_m must be a positive number, got {max_distance_m!r}")
    if not (isinstance(min_visible, (int, float)) and 0 < min_visible <= 1):
        raise ValueError(f"min_visible must be in (0, 1], got {min_visible!r}")
    cam = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(camera).items()}
    return {"camera": cam, "max_distance_m": float(max_distance_m), "min_visible": float(min_visible),
            "traffic": {"seconds": float(seconds), **traffic_settings}}


def sequences_folder(root, seed: int, settings: dict) -> Path:
    digest = hashlib.sha256(json.dumps({"seed": seed, **settings, "pybullet": metadata.version("pybullet")},
                                       sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())  # every thesislib module the generator runs
    return Path(root) / f"sequences-{digest.hexdigest()[:12]}"


def _make_sequence(job) -> str:
    folder, index, seed, settings = job
    camera = WideAngleCamera(**settings["camera"])
    traffic = simulate_traffic(seed * 1000 + index, **settings["traffic"])
    seen = observe(traffic, camera, settings["max_distance_m"], settings["min_visible"])
    arrays = {f"traffic_{k}": getattr(traffic, k) for k in SEQUENCE_FIELDS}
    arrays.update({f"det_{k}": v for k, v in seen.items()})
    arrays["seed"] = np.array(traffic.seed)
    path = shards.shard_path(folder, index)
    atomic_write_npz(path, arrays)
    return str(path)


def generate_sequences(n_sequences: int, seed: int = 0, seconds: float = 60.0, root=None, workers: int = 2,
                       camera: WideAngleCamera | None = None, max_distance_m: float = 30.0, min_visible: float = 0.25,
                       progress: bool = True, **traffic_settings) -> Path:
    """Make (or reuse) ``n_sequences`` sequences of ``seconds`` each; sequence ``k`` simulates the
    traffic of seed ``seed * 1000 + k``. Returns the folder; :func:`load_sequence` reads one."""
    camera = camera or intersection_camera()
    for name, value, low, high in (("n_sequences", n_sequences, 1, 999), ("seed", seed, 0, 2 ** 40),
                                   ("workers", workers, 1, 64)):
        integer(name, value, low=low, high=high)
    simulate_traffic(0, seconds=0.1, warm_up_s=0.0, **traffic_settings)  # validates the settings before any work
    settings = sequence_settings(seconds, camera, max_distance_m, min_visible, **traffic_settings)
    folder = sequences_folder(root or default_root(), int(seed), settings)
    with shards.locked(folder):
        todo = shards.prepare(folder, n_sequences, 1)
        atomic_write_text(folder / "config.json", json.dumps({"seed": int(seed), **settings}, indent=2) + "\n")
        shards.run(_make_sequence, [(str(folder), k, int(seed), settings) for k in todo], 1, workers,
                   "simulating sequences", "sequence", progress, folder=folder)
    return folder


def load_sequence(folder, index: int) -> tuple[Traffic, dict[str, np.ndarray]]:
    """Sequence ``index`` of a :func:`generate_sequences` folder: its :class:`Traffic` and detections."""
    from .movements import make_paths

    data = shards.load(shards.shard_path(folder, index), "thesislib.traffic.sim.sequences.generate_sequences (notebook 08)")
    traffic = Traffic(seed=int(data["seed"]), paths=make_paths(), **{k: data[f"traffic_{k}"] for k in SEQUENCE_FIELDS})
    return traffic, {k: data[f"det_{k}"] for k in DETECTION_FIELDS}
