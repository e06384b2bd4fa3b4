"""Cameras whose pose changes from frame to frame (notebook 07), in pose sets that never overlap.

The lens stays the thesis's (150° rectilinear, 640 x 360); the pole stands near one of the four
corners of the crossing, at a random height, pitch and heading. The ranges of height and pitch are
split into three bands each: the *seen* poses (training, validation, one test split) take both from
the outer bands, the *unseen* poses both from the middle band (between seen ones: interpolation),
and the *extrapolated* poses both from beyond the upper bands (taller poles and steeper pitches
than any seen pose: extrapolation). The *all* set takes each camera from one of the three with
equal chances (the reference that trains on every band, each a third of its frames). Heading and pole position are drawn alike in every set.
``PoseRanges.camera(seed, pose_set)`` gives the same camera for the same seed.

Two more test sets split the extrapolation into its parts (:data:`SHIFTED`): *steeper* is the seen
camera of the same seed with only its pitch moved beyond the seen bands (a rotation about the
camera's centre, the motion Proposition 4.1 is about), *taller* the seen camera with only its height
moved (a translation, outside it). The moved value keeps its place: a value at fraction ``q`` of the
seen bands' total width goes to fraction ``q`` of the extrapolated band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...camera import WideAngleCamera
from ...arguments import number
from .pose_vectors import camera_from_vector, pose_vector  # noqa: F401 (a pose set's cameras, as shards store them)
from .scene import HALF_ROAD_M, INTERSECTION

POSE_SETS = ("seen", "unseen", "extrapolated", "all", "steeper", "taller")
SHIFTED = {"steeper": "pitch_deg", "taller": "height_m"}  # the seen camera, with this one value extrapolated


@dataclass(frozen=True)
class PoseRanges:
    """The documented ranges of the camera's pose; every value is checked when made."""

    height_m: tuple[float, float] = (6.0, 15.0)  # pole height
    pitch_deg: tuple[float, float] = (30.0, 60.0)  # downward tilt of the optical axis
    yaw_deg: tuple[float, float] = (0.0, 360.0)  # heading, clockwise from +y
    pole_offset_m: float = 3.0  # the pole stands within this distance of a corner of the crossing
    extrapolated_height_m: float = 20.0  # the extrapolated poles stand from height_m's top up to this
    extrapolated_pitch_deg: float = 70.0  # and pitch from pitch_deg's top down to this

    def __post_init__(self):
        for name, low, high in (("height_m", 2.0, 50.0), ("pitch_deg", 5.0, 85.0), ("yaw_deg", -360.0, 720.0)):
            value = getattr(self, name)
            if not (isinstance(value, tuple) and len(value) == 2):
                raise ValueError(f"{name} must be a (low, high) pair, got {value!r}")
            lo = number(f"{name}[0]", value[0], low, high)
            hi = number(f"{name}[1]", value[1], low, high)
            if not lo < hi:
                raise ValueError(f"{name} must have low < high, got {value!r}")
        number("pole_offset_m", self.pole_offset_m, 0.0, 20.0)
        for name, high in (("height_m", 50.0), ("pitch_deg", 85.0)):
            top = number(f"extrapolated_{name}", getattr(self, f"extrapolated_{name}"), high=high)
            if not top > getattr(self, name)[1]:
                raise ValueError(f"extrapolated_{name} must lie above {name}'s top ({getattr(self, name)[1]}): the "
                                 f"extrapolated poses go beyond every seen one; got {top}")

    def bands(self, name: str, pose_set: str) -> list[tuple[float, float]]:
        """The intervals of ``height_m`` or ``pitch_deg`` that ``pose_set`` draws from."""
        if pose_set not in POSE_SETS:
            raise ValueError(f"pose_set must be one of {', '.join(POSE_SETS)}; got {pose_set!r}")
        if name not in ("height_m", "pitch_deg"):
            raise ValueError(f"name must be height_m or pitch_deg; got {name!r}")
        lo, hi = getattr(self, name)
        top = getattr(self, f"extrapolated_{name}")
        a, b = lo + (hi - lo) / 3, lo + 2 * (hi - lo) / 3
        if pose_set in SHIFTED:
            pose_set = "extrapolated" if SHIFTED[pose_set] == name else "seen"
        return {"seen": [(lo, a), (b, hi)], "unseen": [(a, b)], "extrapolated": [(hi, top)], "all": [(lo, top)]}[pose_set]

    def _moved(self, name: str, value: float) -> float:
        """A seen ``value`` of ``name`` moved to the same fraction of the extrapolated band (:data:`SHIFTED`)."""
        bands = self.bands(name, "seen")
        width = sum(h - l for l, h in bands)
        q = sum(min(max(value - l, 0.0), h - l) for l, h in bands) / width
        (lo, hi), = self.bands(name, "extrapolated")
        return lo + q * (hi - lo)

    def camera(self, seed: int, pose_set: str) -> WideAngleCamera:
        """The camera of frame seed ``seed`` in ``pose_set``; an ``all`` camera is a seen, unseen or
        extrapolated one with equal chances (every band equally represented); a ``steeper`` or
        ``taller`` one is the seen camera of ``seed`` with one value moved (:data:`SHIFTED`)."""
        if pose_set in SHIFTED:
            seen = self.camera(seed, "seen")
            name = SHIFTED[pose_set]
            moved = {"height_m": seen.height_m, "pitch_deg": seen.pitch_deg}
            moved[name] = self._moved(name, moved[name])
            return WideAngleCamera(**moved, yaw_deg=seen.yaw_deg,
                                   position=np.array([*seen.position[:2], moved["height_m"]]))
        rng = np.random.default_rng([int(seed), 7, POSE_SETS.index(pose_set) if pose_set in POSE_SETS else 0])
        drawn_from = POSE_SETS[int(rng.integers(3))] if pose_set == "all" else pose_set

        def draw(name):
            bands = self.bands(name, drawn_from)
            widths = np.array([h - l for l, h in bands])
            l, h = bands[rng.choice(len(bands), p=widths / widths.sum())]
            return float(rng.uniform(l, h))

        height, pitch = draw("height_m"), draw("pitch_deg")
        yaw = float(rng.uniform(*self.yaw_deg))
        corner = INTERSECTION + rng.choice([-1.0, 1.0], size=2) * (HALF_ROAD_M + 1.5)  # one of the four corners
        r, t = self.pole_offset_m * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi)
        x, y = corner + r * np.array([np.cos(t), np.sin(t)])
        return WideAngleCamera(height_m=height, pitch_deg=pitch, yaw_deg=yaw, position=np.array([x, y, height]))

    def corners(self) -> np.ndarray:
        """The four corners of the crossing ``(4, 2)`` that the poles stand near."""
        return INTERSECTION + np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]]) * (HALF_ROAD_M + 1.5)

    def contains(self, camera: WideAngleCamera, pose_set: str) -> bool:
        """Whether ``camera``'s height and pitch lie in ``pose_set``'s bands (for ``all``: in those of
        one of the three sets)."""
        if pose_set == "all":
            return any(self.contains(camera, p) for p in POSE_SETS[:3])
        inside = lambda v, bands: any(l <= v <= h for l, h in bands)
        return inside(camera.height_m, self.bands("height_m", pose_set)) and \
            inside(camera.pitch_deg, self.bands("pitch_deg", pose_set))
