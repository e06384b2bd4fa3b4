"""The objects dropped into the simulated bins.

Two sources, mixed at random:

- ``mesh``: one of the 1,000 meshes of ``pybullet_data/random_urdfs`` (blobs of about 10 cm);
  PyBullet collides them through their convex hulls, so two of them can never interlock;
- procedural rigid bodies made of several convex parts -- ``stick`` (a capsule), ``vee`` (two
  capsules joined at an angle, like the wire cutters of the thesis's Figure 3.2), ``ell`` and
  ``tee`` (two boxes) -- whose compound, non-convex collision shapes can interlock. Disjoint
  convex bodies can never occlude each other both ways, so these are what make 2-cycles
  possible, as they are in real clutter.
"""

from __future__ import annotations

import numpy as np
from ...simulator import pybullet as pb
import pybullet_data

KINDS = ("mesh", "stick", "vee", "ell", "tee")
KIND_WEIGHTS = (0.35, 0.15, 0.25, 0.15, 0.10)
N_MESHES = 1000


def _capsule_part(length, radius, centre, yaw):
    """A capsule lying along the horizontal direction ``yaw``, centred at ``centre``."""
    orn = pb.getQuaternionFromEuler([0.0, np.pi / 2, yaw])
    return dict(shapeType=pb.GEOM_CAPSULE, radius=radius, length=length, position=list(centre), orientation=orn)


def _box_part(half_extents, centre, yaw):
    orn = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
    return dict(shapeType=pb.GEOM_BOX, halfExtents=list(half_extents), position=list(centre), orientation=orn)


def procedural_parts(kind: str, rng: np.random.Generator, scale: float) -> list[dict]:
    """The convex parts of one procedural object (sizes in metres, times ``scale``)."""
    if kind == "stick":
        return [_capsule_part(rng.uniform(0.10, 0.20) * scale, rng.uniform(0.008, 0.014) * scale, (0, 0, 0), 0.0)]
    if kind == "vee":
        length, radius = rng.uniform(0.08, 0.15) * scale, rng.uniform(0.007, 0.013) * scale
        half_angle = rng.uniform(0.15, 0.6)
        return [_capsule_part(length, radius, (np.cos(s * half_angle) * length / 2, np.sin(s * half_angle) * length / 2, 0),
                              s * half_angle) for s in (-1, 1)]
    if kind in ("ell", "tee"):
        a, b = rng.uniform(0.05, 0.10) * scale, rng.uniform(0.04, 0.08) * scale
        t, h = rng.uniform(0.008, 0.014) * scale, rng.uniform(0.008, 0.02) * scale
        first = _box_part((a, t, h), (0, 0, 0), 0.0)
        offset = (a - t, b, 0) if kind == "ell" else (0, b, 0)
        return [first, _box_part((t, b, h), offset, 0.0)]
    raise ValueError(f"kind must be one of {', '.join(KINDS[1:])} for a procedural object, got {kind!r}")


def add_object(client: int, kind: str, rng: np.random.Generator, position, orientation, scale: float,
               rgba) -> int:
    """Create one object in the simulation; returns its body id."""
    if kind == "mesh":
        index = int(rng.integers(0, N_MESHES))
        body = pb.loadURDF(f"{pybullet_data.getDataPath()}/random_urdfs/{index:03d}/{index:03d}.urdf",
                           list(position), list(orientation), globalScaling=scale, physicsClientId=client)
        pb.changeVisualShape(body, -1, rgbaColor=list(rgba), physicsClientId=client)
        return body
    parts = procedural_parts(kind, rng, scale)
    common = dict(shapeTypes=[q["shapeType"] for q in parts],
                  radii=[q.get("radius", 0.0) for q in parts],
                  lengths=[q.get("length", 0.0) for q in parts],
                  halfExtents=[q.get("halfExtents", [0.0, 0.0, 0.0]) for q in parts])
    collision = pb.createCollisionShapeArray(**common, collisionFramePositions=[q["position"] for q in parts],
                                             collisionFrameOrientations=[q["orientation"] for q in parts],
                                             physicsClientId=client)
    visual = pb.createVisualShapeArray(**common, visualFramePositions=[q["position"] for q in parts],
                                       visualFrameOrientations=[q["orientation"] for q in parts],
                                       rgbaColors=[list(rgba)] * len(parts), physicsClientId=client)
    return pb.createMultiBody(baseMass=0.05, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
                              basePosition=list(position), baseOrientation=list(orientation), physicsClientId=client)


def box_body(client: int, half_extents, position, orientation=(0, 0, 0, 1), rgba=(0.8, 0.2, 0.2, 1.0),
             mass: float = 0.0) -> int:
    """A plain box body (used to build scenes by hand in tests and figures)."""
    collision = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half_extents), physicsClientId=client)
    visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(half_extents), rgbaColor=list(rgba), physicsClientId=client)
    return pb.createMultiBody(mass, collision, visual, list(position), list(orientation), physicsClientId=client)
