"""The thesis's synthetic task of Section 4.4: images of one spherical cap on the S² grid, whose
curved diameter is to be estimated.

A cap of curved diameter ``d`` centred at ``c`` is the set of unit vectors ``x`` with
``angle(c, x) < d / 2``: its arc length across is ``d``. (The thesis's set-builder formula writes
``angle < d``, which would make ``d`` the angular radius; ``reading="radius"`` gives that reading.)
Centres are uniform in area on the band within ``max_lat_deg`` of the equator and ``max_lon_deg``
of the image's central meridian (``alpha = pi``), or anywhere on the sphere (``anywhere=True``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arguments import integer
from .grid import check_bandwidth, s2_grid, s2_points

READINGS = ("diameter", "radius")


@dataclass
class Caps:
    images: np.ndarray  # (n, 2b, 2b) float32: 1 inside the cap (or the covered fraction), 0 outside
    centres: np.ndarray  # (n, 2): (beta, alpha) of each centre
    diameters: np.ndarray  # (n,) curved diameters in radians
    reading: str = "diameter"

    @property
    def radii(self) -> np.ndarray:
        """Angular radius of each cap under the data's reading."""
        return self.diameters / 2 if self.reading == "diameter" else self.diameters


def random_caps(n: int, rng: np.random.Generator, b: int = 16, diameter_range=(np.pi / 8, np.pi / 2),
                max_lat_deg: float = 45.0, max_lon_deg: float = 72.0, anywhere: bool = False,
                antialias: bool = False, reading: str = "diameter", supersample: int = 4) -> Caps:
    """``n`` random caps as binary masks on the grid of bandwidth ``b`` (``antialias``: the fraction
    of each pixel's area inside the cap, from ``supersample`` x ``supersample`` area-weighted samples)."""
    integer("n", n, low=0)
    b = check_bandwidth("b", b)
    low, high = diameter_range
    if not 0 < low < high <= np.pi:
        raise ValueError(f"diameter_range must satisfy 0 < low < high <= pi, got {diameter_range!r}")
    if not 0 <= max_lat_deg <= 90 or not 0 <= max_lon_deg <= 180:
        raise ValueError(f"max_lat_deg must be in [0, 90] and max_lon_deg in [0, 180]; got {max_lat_deg}, {max_lon_deg}")
    if reading not in READINGS:
        raise ValueError(f"reading must be one of {', '.join(READINGS)}; got {reading!r}")
    lat, lon = (90.0, 180.0) if anywhere else (max_lat_deg, max_lon_deg)
    z = rng.uniform(-np.sin(np.radians(lat)), np.sin(np.radians(lat)), n)  # uniform in area
    beta = np.arccos(z)
    alpha = np.pi + rng.uniform(-np.radians(lon), np.radians(lon), n)
    diameters = rng.uniform(low, high, n)
    radii = diameters / 2 if reading == "diameter" else diameters
    centres = s2_points(beta, alpha)  # (n, 3)
    grid_beta, grid_alpha = s2_grid(b)
    if antialias:
        s = int(supersample)
        offsets = (np.arange(s) + 0.5) / s - 0.5  # within a pixel, in pixel units
        db, da = np.pi / (2 * b), 2 * np.pi / (2 * b)
        sub_b = (grid_beta[:, None] + offsets[None, :] * db).reshape(-1)  # (2b * s,)
        sub_a = (grid_alpha[:, None] + offsets[None, :] * da).reshape(-1)
        points = s2_points(sub_b[:, None], sub_a[None, :])  # (2bs, 2bs, 3)
        weight = np.sin(sub_b)[:, None] * np.ones(len(sub_a))[None, :]
    else:
        points = s2_points(grid_beta[:, None], grid_alpha[None, :])
    images = np.empty((n, 2 * b, 2 * b), dtype=np.float32)
    for i in range(n):
        inside = points @ centres[i] > np.cos(radii[i])
        if antialias:
            w = (inside * weight).reshape(2 * b, s, 2 * b, s).sum(axis=(1, 3))
            images[i] = w / weight.reshape(2 * b, s, 2 * b, s).sum(axis=(1, 3))
        else:
            images[i] = inside
    return Caps(images=images, centres=np.stack([beta, alpha % (2 * np.pi)], axis=1), diameters=diameters,
                reading=reading)
