"""A camera's pose as the five numbers a shard of frames stores, and the camera back from them: the
piece that the frames (:mod:`thesislib.traffic.sim.frames`, which write them) and the pose sets
(:mod:`thesislib.traffic.sim.poses`, whose cameras they are) share, here so that neither imports
the other for it."""

from __future__ import annotations

import numpy as np

from ...camera import WideAngleCamera


def pose_vector(camera: WideAngleCamera) -> np.ndarray:
    """``(x, y, height, pitch, yaw)`` of a camera, metres and degrees: what a shard stores."""
    return np.array([camera.position[0], camera.position[1], camera.height_m, camera.pitch_deg, camera.yaw_deg])


def camera_from_vector(pose) -> WideAngleCamera:
    """The inverse of :func:`pose_vector` (the thesis's lens)."""
    x, y, h, pitch, yaw = (float(v) for v in pose)
    return WideAngleCamera(height_m=h, pitch_deg=pitch, yaw_deg=yaw, position=np.array([x, y, h]))
