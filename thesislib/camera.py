"""The wide-angle camera of Chapter 4, shared by the projection notebook and the traffic simulator.

As in the thesis (4.2): a camera above street-light height, pitched 45 degrees down, with a
150-degree horizontal field of view. The world frame has the road in the plane ``z = 0``; the
camera sits at ``(0, 0, height_m)`` and looks along ``+y`` (turned by ``yaw_deg`` towards ``+x``)
tilted down by ``pitch_deg``.

Camera coordinates follow the thesis's Section 4.3: ``î`` (index 0) is the optical axis, ``ĵ``
(index 1) the horizontal image direction (to the right), ``k̂`` (index 2) up in the image.

Two images of the same rays are offered:

- ``project`` -- the rectilinear (pinhole) image: pixel offsets proportional to ``tan`` of the
  angles, with square pixels and the horizontal field of view filling the image width;
- ``project_spherical`` -- the equiangular (equirectangular) image of the camera's sphere:
  pixel offsets proportional to azimuth and elevation, with the same horizontal field of view.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .arguments import integer

@dataclass(frozen=True)
class WideAngleCamera:
    height_m: float = 12.0  # a few metres above street-light height
    pitch_deg: float = 45.0  # downward tilt of the optical axis
    yaw_deg: float = 0.0  # heading of the optical axis about the vertical, clockwise from +y (towards +x)
    hfov_deg: float = 150.0  # horizontal field of view
    width: int = 640  # image width in pixels
    height: int = 360  # image height in pixels
    position: np.ndarray = field(default=None)  # world position; default (0, 0, height_m)

    def __post_init__(self):
        for name in ("height_m", "hfov_deg"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not 0 < self.hfov_deg < 180:
            raise ValueError(f"hfov_deg must be in ]0, 180[ for a rectilinear camera, got {self.hfov_deg!r}")
        if not -90 <= self.pitch_deg <= 90:
            raise ValueError(f"pitch_deg must be in [-90, 90], got {self.pitch_deg!r}")
        for name in ("width", "height"):
            value = getattr(self, name)
            integer(name, value, low=8, unit="pixels")
        pos = np.array([0.0, 0.0, self.height_m]) if self.position is None else np.asarray(self.position, float)
        object.__setattr__(self, "position", pos)

    # ------------------------------------------------------------------ frames
    @cached_property
    def rotation(self) -> np.ndarray:
        """Rows are the camera axes (î forward, ĵ right, k̂ up) in world coordinates (computed once:
        the camera is frozen; do not write to the array)."""
        p, y = np.radians(self.pitch_deg), np.radians(self.yaw_deg)
        forward = np.array([np.sin(y) * np.cos(p), np.cos(y) * np.cos(p), -np.sin(p)])
        right = np.array([np.cos(y), -np.sin(y), 0.0])
        up = np.cross(right, forward)
        rotation = np.stack([forward, right, up])
        rotation.setflags(write=False)
        return rotation

    def to_camera(self, points_world) -> np.ndarray:
        """World points ``(..., 3)`` in camera coordinates (î, ĵ, k̂)."""
        return (np.asarray(points_world, float) - self.position) @ self.rotation.T

    def to_world(self, points_camera) -> np.ndarray:
        return np.asarray(points_camera, float) @ self.rotation + self.position

    # ------------------------------------------------------------------ images
    @property
    def focal_px(self) -> float:
        """Focal length in pixels of the rectilinear image (the HFOV spans the image width)."""
        return (self.width / 2) / np.tan(np.radians(self.hfov_deg) / 2)

    @property
    def radians_per_px(self) -> float:
        """Angular pitch of the equiangular image (the HFOV spans the image width)."""
        return np.radians(self.hfov_deg) / self.width

    @property
    def centre(self) -> tuple[float, float]:
        return self.width / 2, self.height / 2

    def project(self, points_world) -> np.ndarray:
        """Rectilinear pixels ``(..., 2)`` as (u right, v down); NaN behind the camera."""
        c = self.to_camera(points_world)
        depth = np.where(c[..., 0] > 1e-9, c[..., 0], np.nan)
        cu, cv = self.centre
        return np.stack([cu + self.focal_px * c[..., 1] / depth, cv - self.focal_px * c[..., 2] / depth], axis=-1)

    def project_spherical(self, points_world) -> np.ndarray:
        """Equiangular pixels ``(..., 2)``: azimuth and elevation, linear in angle."""
        c = self.to_camera(points_world)
        azimuth = np.arctan2(c[..., 1], c[..., 0])
        elevation = np.arctan2(c[..., 2], np.hypot(c[..., 0], c[..., 1]))
        cu, cv = self.centre
        return np.stack([cu + azimuth / self.radians_per_px, cv - elevation / self.radians_per_px], axis=-1)

    def ray(self, u, v) -> np.ndarray:
        """Unit world direction of the rectilinear pixel ``(u, v)``."""
        cu, cv = self.centre
        d = np.stack(np.broadcast_arrays((1.0 + 0 * np.asarray(u, float)), (np.asarray(u, float) - cu) / self.focal_px,
                                         -(np.asarray(v, float) - cv) / self.focal_px), axis=-1)
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        return d @ self.rotation

    def ground_point(self, u, v) -> np.ndarray:
        """Where the ray of rectilinear pixel ``(u, v)`` meets the road ``z = 0`` (NaN above the horizon)."""
        d = self.ray(u, v)
        t = np.where(d[..., 2] < -1e-12, -self.position[2] / np.where(d[..., 2] == 0, 1, d[..., 2]), np.nan)
        return self.position + t[..., None] * d


_CORNER_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def box_corners(centre, size, yaw=0.0) -> np.ndarray:
    """The eight corners ``(..., 8, 3)`` of oriented 3D boxes resting on their centres' height.

    ``centre`` ``(..., 3)`` is a box's centroid, ``size`` ``(..., 3)`` its (length, width, height)
    in metres and ``yaw`` ``(...)`` its heading about the vertical axis (radians, 0 along +x);
    one box gives ``(8, 3)``, several broadcast together.
    """
    centre, size, yaw = np.asarray(centre, float), np.asarray(size, float), np.asarray(yaw, float)
    local = _CORNER_SIGNS * size[..., None, :] / 2
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    x, y = local[..., 0], local[..., 1]
    turned = np.stack([c * x - s * y, s * x + c * y, local[..., 2]], axis=-1)
    return turned + centre[..., None, :]


BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
