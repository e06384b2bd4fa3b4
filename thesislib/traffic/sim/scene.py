"""Simulated wide-angle intersections (thesis Sections 4.1-4.2, CARLA replaced by PyBullet).

An intersection of two four-lane roads (3.5 m lanes, dashed lane markings, raised sidewalks), with
poles, building faces and trees that can hide vehicles, seen by the camera of
:mod:`thesislib.camera` (12 m high, 45 degrees down, 150 degrees wide) on the pole of the south-west
corner, turned towards the crossing. Vehicles
of five kinds (car, van, bus, truck, motorcycle) are built from boxes with plausible dimensions
and random colours and placed along the lanes with realistic gaps, close pairs included;
pedestrians and cyclists are optional distractors; the sun's direction and colour are random.

Ground truth per vehicle: the eight corners of its oriented 3D box, its centroid (the thesis's
position), yaw, kind, segmentation mask, visible fraction (visible pixels over the pixels of the
vehicle rendered alone), ``box_corners`` -- the box around its projected 3D corners, as the thesis
builds it (too large, never too small) -- and ``box_mask``, the tight box of its visible mask
(``None`` when nothing of it is visible). Vehicles within ``max_distance_m`` of the camera count as
detected (the thesis used 30 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from ...simulator import pybullet as pb
import pybullet_data

from ...arguments import integer
from ...camera import WideAngleCamera, box_corners
from .boxes import corner_box

# kind: (length, width, height) ranges in metres, and the share of traffic
VEHICLE_KINDS = {
    "car": ((4.0, 4.9), (1.7, 1.9), (1.4, 1.6), 0.55),
    "van": ((4.8, 5.6), (1.9, 2.1), (1.9, 2.4), 0.15),
    "bus": ((10.5, 12.5), (2.45, 2.55), (3.0, 3.3), 0.08),
    "truck": ((7.5, 10.0), (2.4, 2.55), (3.0, 3.6), 0.10),
    "motorcycle": ((1.9, 2.2), (0.7, 0.9), (1.2, 1.4), 0.12),
}
LANE_WIDTH_M = 3.5
HALF_ROAD_M = 2 * LANE_WIDTH_M
INTERSECTION = np.array([HALF_ROAD_M + 1.5, HALF_ROAD_M + 1.5])  # the camera's pole stands at its south-west corner


def intersection_camera(**kwargs) -> WideAngleCamera:
    """The camera of the thesis's Section 4.2 on the corner pole, turned towards the crossing."""
    return WideAngleCamera(**{"yaw_deg": 45.0, **kwargs})
ROAD_LENGTH_M = 70.0
NEAR, FAR = 0.5, 150.0


@dataclass
class Frame:
    seed: int
    rgb: np.ndarray  # (H, W, 3) uint8
    segmentation: np.ndarray  # (H, W) int64: vehicle index, -1 elsewhere
    vehicles: list[dict[str, Any]]
    camera: WideAngleCamera
    time_s: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def detected(self) -> list[dict[str, Any]]:
        return [v for v in self.vehicles if v["detected"]]


def _box_shape(client, half_extents, rgba, offset=(0, 0, 0)):
    return (pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half_extents), collisionFramePosition=list(offset),
                                    physicsClientId=client),
            pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(half_extents), rgbaColor=list(rgba),
                                 visualFramePosition=list(offset), physicsClientId=client))


def _static_box(client, centre, half_extents, rgba, yaw=0.0):
    col, vis = _box_shape(client, half_extents, rgba)
    return pb.createMultiBody(0, col, vis, list(centre), pb.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=client)


def build_world(client, rng):
    """Roads, markings, sidewalks, buildings' faces, poles and trees."""
    cx, cy = INTERSECTION
    asphalt, line, curb = [0.22, 0.22, 0.24, 1], [0.92, 0.92, 0.88, 1], [0.62, 0.6, 0.57, 1]
    _static_box(client, [cx, cy, -0.05], [ROAD_LENGTH_M, ROAD_LENGTH_M, 0.05], [0.35, 0.45, 0.3, 1])  # grass
    _static_box(client, [cx, cy, 0.005], [ROAD_LENGTH_M, HALF_ROAD_M, 0.005], asphalt)
    _static_box(client, [cx, cy, 0.005], [HALF_ROAD_M, ROAD_LENGTH_M, 0.005], asphalt)
    for axis in (0, 1):  # dashed centre lines and lane lines, interrupted at the crossing
        for offset, dashed in ((0.0, False), (-LANE_WIDTH_M, True), (LANE_WIDTH_M, True)):
            for start in np.arange(HALF_ROAD_M + 1.0, ROAD_LENGTH_M, 6.0 if dashed else ROAD_LENGTH_M):
                length = 3.0 if dashed else ROAD_LENGTH_M - HALF_ROAD_M - 1.0
                for sign in (-1, 1):
                    mid = sign * (start + length / 2)
                    centre = [cx + mid, cy + offset, 0.012] if axis == 0 else [cx + offset, cy + mid, 0.012]
                    half = [length / 2, 0.08, 0.002] if axis == 0 else [0.08, length / 2, 0.002]
                    _static_box(client, centre, half, line)
    blockers = []
    for sx in (-1, 1):  # sidewalks and buildings at the four corners
        for sy in (-1, 1):
            corner = INTERSECTION + [sx * (HALF_ROAD_M + 1.5), sy * (HALF_ROAD_M + 1.5)]
            _static_box(client, [corner[0] + sx * 30, corner[1], 0.08], [31.5, 1.5, 0.08], curb)
            _static_box(client, [corner[0], corner[1] + sy * 30, 0.08], [1.5, 31.5, 0.08], curb)
            if rng.random() < 0.7 and not (sx < 0 and sy < 0):  # the camera's own corner stays open
                h = rng.uniform(6, 15)
                far = INTERSECTION + [sx * (HALF_ROAD_M + 3 + 8), sy * (HALF_ROAD_M + 3 + 8)]
                colour = [*rng.uniform(0.45, 0.8, 3), 1]
                blockers.append(_static_box(client, [far[0], far[1], h / 2], [7, 7, h / 2], colour))
            pole = INTERSECTION + [sx * (HALF_ROAD_M + 0.6), sy * (HALF_ROAD_M + 0.6)]
            blockers.append(_static_box(client, [pole[0], pole[1], 4.0], [0.12, 0.12, 4.0], [0.3, 0.3, 0.32, 1]))
    for _ in range(int(rng.integers(2, 6))):  # trees: a trunk and a crown, along the sidewalks
        along, side = rng.uniform(HALF_ROAD_M + 4, 40), rng.choice([-1, 1])
        pos = INTERSECTION + ([along * rng.choice([-1, 1]), side * (HALF_ROAD_M + 2.0)] if rng.random() < 0.5
                              else [side * (HALF_ROAD_M + 2.0), along * rng.choice([-1, 1])])
        _static_box(client, [pos[0], pos[1], 1.5], [0.2, 0.2, 1.5], [0.4, 0.28, 0.15, 1])
        radius = rng.uniform(1.8, 2.8)  # the crown: seen in images and blocking rays (notebook 08's visibility)
        crown = pb.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=[0.15, 0.45, 0.15, 1], physicsClientId=client)
        solid = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=client)
        blockers.append(pb.createMultiBody(0, solid, crown, [pos[0], pos[1], 4.2], physicsClientId=client))
    return blockers


def _vehicle_body(client, kind, size, rgba):
    """A vehicle from boxes: a body and (cars, vans, trucks) a cabin; its frame is its 3D box centre."""
    length, width, height = size
    glass = [0.15, 0.18, 0.22, 1]
    shapes = []
    if kind in ("car", "van"):
        low = 0.55 * height
        shapes.append(([length / 2, width / 2, low / 2], rgba, [0, 0, -height / 2 + low / 2]))
        cabin = 0.55 * length if kind == "car" else 0.8 * length
        shapes.append(([cabin / 2, width / 2 * 0.92, (height - low) / 2], glass,
                       [-0.05 * length, 0, -height / 2 + low + (height - low) / 2]))
    elif kind == "truck":
        cab = 0.22 * length
        shapes.append(([cab / 2, width / 2, height * 0.4], rgba, [length / 2 - cab / 2, 0, -height / 2 + height * 0.4]))
        shapes.append(([(length - cab) / 2 - 0.1, width / 2, height / 2], [0.8, 0.8, 0.82, 1], [-cab / 2, 0, 0]))
    else:  # bus, motorcycle: one block
        shapes.append(([length / 2, width / 2, height / 2], rgba, [0, 0, 0]))
    vis = pb.createVisualShapeArray([pb.GEOM_BOX] * len(shapes), halfExtents=[s[0] for s in shapes],
                                    rgbaColors=[s[1] for s in shapes], visualFramePositions=[s[2] for s in shapes],
                                    physicsClientId=client)
    return pb.createMultiBody(0, -1, vis, [0, 0, -100], physicsClientId=client)


def _lanes():
    """Lane centre lines: (point, unit direction) for the eight lanes, driving on the right."""
    lanes = []
    for offset in (LANE_WIDTH_M / 2, 1.5 * LANE_WIDTH_M):
        lanes.append((INTERSECTION + [0, -offset], np.array([1.0, 0.0])))  # eastbound, south half
        lanes.append((INTERSECTION + [0, offset], np.array([-1.0, 0.0])))  # westbound
        lanes.append((INTERSECTION + [offset, 0], np.array([0.0, 1.0])))  # northbound, east half
        lanes.append((INTERSECTION + [-offset, 0], np.array([0.0, -1.0])))  # southbound
    return lanes


def _place_vehicles(rng, n_vehicles, close_pair_rate):
    """Vehicles along lanes: ``(kind, size, centre_xy, yaw, speed)``, gaps drawn per lane, some
    bumper-to-bumper; crossing lanes keep out of the intersection box (no overlapping vehicles)."""
    placed = []
    lanes = _lanes()
    per_lane = rng.multinomial(n_vehicles, np.full(len(lanes), 1 / len(lanes)))
    kinds = list(VEHICLE_KINDS)
    weights = np.array([v[3] for v in VEHICLE_KINDS.values()])
    for lane_index, ((point, direction), count) in enumerate(zip(lanes, per_lane)):
        crossing = lane_index % 4 >= 2  # north-south lanes wait outside the crossing
        s = rng.uniform(-ROAD_LENGTH_M + 10, -ROAD_LENGTH_M + 25)
        for _ in range(count):
            kind = str(rng.choice(kinds, p=weights / weights.sum()))
            (l0, l1), (w0, w1), (h0, h1), _ = VEHICLE_KINDS[kind]
            size = np.array([rng.uniform(l0, l1), rng.uniform(w0, w1), rng.uniform(h0, h1)])
            gap = rng.uniform(0.5, 2.5) if rng.random() < close_pair_rate else rng.exponential(12.0) + 4.0
            s += gap + size[0] / 2
            if crossing and -HALF_ROAD_M - size[0] / 2 - 1 < s < HALF_ROAD_M + size[0] / 2 + 1:
                s = HALF_ROAD_M + size[0] / 2 + 1.5
            if s + size[0] / 2 > ROAD_LENGTH_M - 5:
                break
            centre = point + s * direction
            yaw = float(np.arctan2(direction[1], direction[0]))
            speed = rng.uniform(3.0, 13.0) if kind != "bus" else rng.uniform(3.0, 10.0)
            placed.append({"kind": kind, "size": size, "centre": centre, "yaw": yaw, "speed": speed,
                           "direction": direction, "lane": lane_index})
            s += size[0] / 2
    return placed


def _distractors(client, rng, n):
    """Pedestrians (thin boxes on sidewalks) and cyclists (on the road edge)."""
    bodies = []
    for _ in range(n):
        cyclist = rng.random() < 0.4
        along = rng.uniform(-35, 35)
        side = rng.choice([-1, 1]) * (HALF_ROAD_M + (-0.6 if cyclist else 1.5))
        pos = INTERSECTION + ([along, side] if rng.random() < 0.5 else [side, along])
        half = [0.9, 0.3, 0.85] if cyclist else [0.25, 0.2, 0.87]
        bodies.append(_static_box(client, [pos[0], pos[1], half[2]], half, [*rng.uniform(0.2, 0.9, 3), 1],
                                  yaw=rng.uniform(0, 2 * np.pi)))
    return bodies


def _matrices(camera: WideAngleCamera):
    eye = camera.position
    forward, up = camera.rotation[0], camera.rotation[2]
    view = pb.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), up.tolist())
    vfov = 2 * np.degrees(np.arctan((camera.height / 2) / camera.focal_px))
    proj = pb.computeProjectionMatrixFOV(vfov, camera.width / camera.height, NEAR, FAR)
    return view, proj


def _render(client, camera, light=None, lit=True):
    view, proj = _matrices(camera)
    kwargs = dict(renderer=pb.ER_TINY_RENDERER, physicsClientId=client)
    if lit:
        kwargs.update(lightDirection=light["direction"], lightColor=light["color"], lightAmbientCoeff=light["ambient"],
                      lightDiffuseCoeff=0.6, lightSpecularCoeff=0.1, shadow=1)
    _, _, rgb, _, seg = pb.getCameraImage(camera.width, camera.height, view, proj, **kwargs)
    rgb = np.asarray(rgb, dtype=np.uint8).reshape(camera.height, camera.width, 4)[..., :3].copy()
    return rgb, np.asarray(seg, dtype=np.int64).reshape(camera.height, camera.width)


def _tight_box(mask):
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    if not len(rows):
        return None
    return np.array([cols[0], rows[0], cols[-1] + 1, rows[-1] + 1], dtype=np.float32)


def simulate_sequence(seed: int, n_frames: int = 1, dt_s: float = 0.5, n_vehicles: int | None = None,
                      camera: WideAngleCamera | None = None, max_distance_m: float = 30.0, distractors: bool = True,
                      close_pair_rate: float = 0.25, visible_fraction: bool = True) -> list[Frame]:
    """Frames of one intersection: vehicles keep their lanes and speeds, ``dt_s`` apart.

    ``visible_fraction``: each seen vehicle's visible pixels over its pixels when rendered alone (one
    more render per vehicle, a sixth to a quarter of a frame's time); ``False`` records NaN instead."""
    camera = camera or intersection_camera()
    for name, value, low in (("n_frames", n_frames, 1), ("seed", seed, 0)):
        integer(name, value, low=low)
    integer("n_vehicles", n_vehicles, low=0, high=80, optional=True)
    if not (isinstance(max_distance_m, (int, float)) and max_distance_m > 0):
        raise ValueError(f"max_distance_m must be a positive number, got {max_distance_m!r}")
    if not (isinstance(dt_s, (int, float)) and dt_s >= 0):
        raise ValueError(f"dt_s must be a non-negative number, got {dt_s!r}")
    if not 0 <= close_pair_rate <= 1:
        raise ValueError(f"close_pair_rate must be in [0, 1], got {close_pair_rate!r}")
    rng = np.random.default_rng([int(seed), 7])
    n = int(rng.integers(8, 25)) if n_vehicles is None else int(n_vehicles)
    client = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        build_world(client, rng)
        if distractors:
            _distractors(client, rng, int(rng.integers(2, 8)))
        vehicles = _place_vehicles(rng, n, close_pair_rate)
        for v in vehicles:
            v["colour"] = [*rng.uniform(0.05, 0.95, 3), 1.0]
            v["body"] = _vehicle_body(client, v["kind"], v["size"], v["colour"])
        sun = rng.normal(size=3)
        sun[2] = abs(sun[2]) + 0.8
        light = {"direction": (sun / np.linalg.norm(sun)).tolist(), "color": rng.uniform(0.85, 1.0, 3).tolist(),
                 "ambient": float(rng.uniform(0.45, 0.65))}
        frames = []
        for f in range(n_frames):
            for v in vehicles:
                centre = v["centre"] + f * dt_s * v["speed"] * v["direction"]
                v["now"] = np.array([centre[0], centre[1], v["size"][2] / 2 + 0.01])
                pb.resetBasePositionAndOrientation(v["body"], v["now"].tolist(), pb.getQuaternionFromEuler([0, 0, v["yaw"]]),
                                                   physicsClientId=client)
            frames.append(_label_frame(client, camera, light, vehicles, int(seed), f * dt_s, max_distance_m,
                                       visible_fraction))
        return frames
    finally:
        pb.disconnect(physicsClientId=client)


def _visible_fractions(client, camera, vehicles, out) -> list[float]:
    """Each vehicle's visible pixels over its pixels when rendered alone (everything else moved away)."""
    everything = [pb.getBodyUniqueId(i, physicsClientId=client) for i in range(pb.getNumBodies(physicsClientId=client))]
    poses = {b: pb.getBasePositionAndOrientation(b, physicsClientId=client) for b in everything}
    for b in everything:
        pb.resetBasePositionAndOrientation(b, [0, 0, -500], [0, 0, 0, 1], physicsClientId=client)
    fractions = []
    for v, item in zip(vehicles, out):
        if item["visible_pixels"] == 0:  # nothing seen: the fraction is 0 without rendering it alone
            fractions.append(0.0)
            continue
        pb.resetBasePositionAndOrientation(v["body"], *poses[v["body"]], physicsClientId=client)
        _, alone = _render(client, camera, lit=False)
        pb.resetBasePositionAndOrientation(v["body"], [0, 0, -500], [0, 0, 0, 1], physicsClientId=client)
        total = int((alone == v["body"]).sum())
        fractions.append(item["visible_pixels"] / total if total else 0.0)
    for b, (pos, orn) in poses.items():
        pb.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=client)
    return fractions


def _label_frame(client, camera, light, vehicles, seed, time_s, max_distance_m, visible_fraction=True) -> Frame:
    rgb, seg = _render(client, camera, light)
    out, segmentation = [], np.full(seg.shape, -1, dtype=np.int64)
    for k, v in enumerate(vehicles):
        corners = box_corners(v["now"], v["size"], v["yaw"])
        pixels = camera.project(corners)
        in_front = np.all(np.isfinite(pixels))
        mask = seg == v["body"]
        segmentation[mask] = k
        out.append({"kind": v["kind"], "size": v["size"].tolist(), "yaw": v["yaw"], "lane": v["lane"],
                    "speed_mps": v["speed"], "corners3d": corners, "centroid": corners.mean(axis=0),
                    "distance_m": float(np.linalg.norm(corners.mean(axis=0) - camera.position)),
                    "box_corners": corner_box(pixels) if in_front else None, "box_mask": _tight_box(mask),
                    "mask": mask, "visible_pixels": int(mask.sum())})
    for item, fraction in zip(out, _visible_fractions(client, camera, vehicles, out) if visible_fraction
                              else [float("nan")] * len(out)):
        item["visible_fraction"] = fraction
    for item in out:
        item["detected"] = bool(item["distance_m"] <= max_distance_m and item["visible_pixels"] > 0)
    return Frame(seed=seed, rgb=rgb, segmentation=segmentation, vehicles=out, camera=camera, time_s=time_s)


def simulate_frame(seed: int, **kwargs) -> Frame:
    """One frame (the first of :func:`simulate_sequence`); the same seed gives the same frame."""
    return simulate_sequence(seed, n_frames=1, **kwargs)[0]
