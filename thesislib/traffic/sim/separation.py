"""The closest distance between two vehicles' oriented 3D boxes (beyond the thesis, Section 4.5).

The thesis measured the distance between box centres and listed, among its limitations, that the
closest distance between the two vehicles says more about a close call: two buses bumper to
bumper are metres apart centre to centre. We compute it with Bullet's own closest-point query
(GJK on box collision shapes), in a headless PyBullet client of its own.
"""

from __future__ import annotations

import numpy as np
from ...simulator import pybullet as pb


def closest_distances(centres, sizes, yaws, pairs) -> np.ndarray:
    """Closest distance in metres between boxes ``a`` and ``b`` for every row ``(a, b)`` of ``pairs``.

    Boxes are given by their centres ``(N, 3)``, sizes ``(N, 3)`` as (length, width, height) and
    yaws ``(N,)`` in radians (as :func:`thesislib.camera.box_corners`). Boxes that touch or
    overlap are 0 apart.
    """
    centres = np.asarray(centres, float).reshape(-1, 3)
    sizes = np.asarray(sizes, float).reshape(-1, 3)
    yaws = np.asarray(yaws, float).reshape(-1)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    n = len(centres)
    if len(sizes) != n or len(yaws) != n:
        raise ValueError(f"centres, sizes and yaws must describe the same boxes; got {n}, {len(sizes)}, {len(yaws)}")
    if np.any(sizes <= 0):
        raise ValueError("sizes must be positive")
    if len(pairs) and (pairs.min() < 0 or pairs.max() >= n):
        raise ValueError(f"pairs must index the {n} boxes")
    out = np.zeros(len(pairs))
    if not len(pairs):
        return out
    client = pb.connect(pb.DIRECT)
    try:
        bodies = {}

        def body(k):
            if k not in bodies:
                shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(sizes[k] / 2).tolist(), physicsClientId=client)
                bodies[k] = pb.createMultiBody(0, shape, basePosition=centres[k].tolist(),
                                               baseOrientation=pb.getQuaternionFromEuler([0, 0, yaws[k]]),
                                               physicsClientId=client)
            return bodies[k]

        reach = float(np.linalg.norm(sizes, axis=1).max() + np.ptp(centres, axis=0).max() + 1.0)
        for i, (a, b) in enumerate(pairs):
            points = pb.getClosestPoints(body(int(a)), body(int(b)), distance=reach, physicsClientId=client)
            out[i] = max(0.0, min(p[8] for p in points)) if points else np.inf
    finally:
        pb.disconnect(physicsClientId=client)
    return out
