"""Projected distances under rigid motions (thesis Section 4.3, Propositions 4.1-4.3).

Conventions of the thesis: the camera sits at the origin and looks along ``î = (1, 0, 0)``; the
sensor is the plane ``P = {x : x · î = D}``; ``proj_P(x) = D x / (x · î)``; ``d_P(x, y)`` is the
distance between the projections of ``x`` and ``y``. A rigid motion ``(R, t)`` acts by
``x -> R x + t`` and composes as ``(R1, t1) · (R2, t2) = (R1 R2, R1 t2 + t1)``.

Two readings of the thesis's text are made explicit here (the book discusses both):

- the set ``C2`` of the decomposition (4.15) is printed as the rotations fixing every vector
  orthogonal to ``î`` (only the identity); the proof uses it as the rotations *about an axis
  orthogonal to* ``î``, which is what :func:`decompose` returns;
- the set ``C3`` is printed with ``t · î = |t|`` (forward translations only); the proof uses
  translations along ``±î``, which is what :func:`decompose` returns.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

I_HAT = np.array([1.0, 0.0, 0.0])


def proj_plane(x, D: float = 1.0) -> np.ndarray:
    """Rectilinear projection onto ``P = {x · î = D}``: ``D x / (x · î)`` (inf/NaN where ``x · î = 0``)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return D * x / x[..., :1]


def projected_distance(x, y, D: float = 1.0) -> np.ndarray:
    """``d_P(x, y)``, vectorised over leading dimensions of ``(..., 3)`` arrays."""
    return np.linalg.norm(proj_plane(x, D) - proj_plane(y, D), axis=-1)


def angular_distance(x, y) -> np.ndarray:
    """The distance after projection onto the unit sphere: the angle between ``x`` and ``y``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    cross = np.linalg.norm(np.cross(x, y), axis=-1)
    return np.arctan2(cross, np.sum(x * y, axis=-1))  # stable for small and large angles


def rotation_matrix(rotvec) -> np.ndarray:
    """The rotation of angle ``|n|`` about the axis ``n`` (SciPy's ``Rotation.from_rotvec``)."""
    return Rotation.from_rotvec(np.asarray(rotvec, dtype=float)).as_matrix()


def rotation_vector(R) -> np.ndarray:
    """The rotation vector of ``R``, angle in [0, π] (SciPy's ``Rotation.as_rotvec``)."""
    return Rotation.from_matrix(np.asarray(R, dtype=float)).as_rotvec()


def check_rigid(R, t):
    R = np.asarray(R, dtype=float)
    t = np.asarray(t, dtype=float)
    if R.shape != (3, 3) or t.shape != (3,):
        raise ValueError(f"R must be 3x3 and t a 3-vector, got shapes {R.shape} and {t.shape}")
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise ValueError("R must be a rotation matrix (orthogonal with determinant +1)")
    return R, t


def compose(*motions):
    """The product ``g1 · g2 · ...`` of rigid motions ``(R, t)``."""
    R, t = np.eye(3), np.zeros(3)
    for R2, t2 in motions:
        R, t = R @ R2, R @ t2 + t
    return R, t


def apply(motion, x) -> np.ndarray:
    R, t = motion
    return np.asarray(x, float) @ R.T + t


def decompose(R, t):
    """The decomposition (4.15): ``(R, t) = c4 · c3 · c2 · c1``, each factor an ``(R, t)`` pair.

    ``c1`` rotates about ``î``; ``c2`` rotates about an axis orthogonal to ``î`` (the smallest
    rotation taking ``î`` to ``R î``; for ``R î = -î``, the half-turn about ``ĵ``); ``c3`` translates along ``î``; ``c4`` translates orthogonally
    to ``î``.
    """
    R, t = check_rigid(R, t)
    target = R @ I_HAT
    axis = np.cross(I_HAT, target)
    s, c = np.linalg.norm(axis), float(I_HAT @ target)
    if s > 1e-12:
        R_r = rotation_matrix(axis / s * np.arctan2(s, c))
    elif c > 0:
        R_r = np.eye(3)
    else:  # R î = -î: every half-turn about an axis orthogonal to î takes î there; take ĵ
        R_r = rotation_matrix(np.pi * np.array([0.0, 1.0, 0.0]))
    R_i = R_r.T @ R
    t_i = (t @ I_HAT) * I_HAT
    t_r = t - t_i
    return (np.eye(3), t_r), (np.eye(3), t_i), (R_r, np.zeros(3)), (R_i, np.zeros(3))


def preserves_projected_distances(R, t, atol: float = 1e-9) -> bool:
    """Proposition 4.1's characterisation: no translation and ``R î = ±î``."""
    R, t = check_rigid(R, t)
    return bool(np.linalg.norm(t) <= atol and abs(abs(R[0, 0]) - 1.0) <= atol)


def prop43_counterexample(rotvec, D: float = 1.0, radius: float = 1.0):
    """The points ``a, b, c`` of the proof of Proposition 4.3 for the rotation vector ``n``.

    ``n`` must satisfy condition (4.1): ``0 < |n| < π`` and ``n · î = 0``. The points lie on
    the circle of radius ``radius`` centred at the origin in the plane orthogonal to ``n``, at
    angles ``ε1 - ε2``, ``ε1`` and ``ε1 + ε2`` from the axis ``m = î × n / |n|`` towards ``î``,
    with ``ε1 = (π - θ)/2`` and ``ε2`` the middle of ``]0, u2[``, so that (4.7) holds:
    ``d_P(a, b) = d_P(Rb, Rc) > d_P(b, c) = d_P(Ra, Rb)``.
    """
    n = np.asarray(rotvec, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)):
        raise ValueError(f"rotvec must be a finite 3-vector, got {rotvec!r}")
    theta = float(np.linalg.norm(n))
    if not 0.0 < theta < np.pi:
        raise ValueError(f"rotvec must have 0 < |n| < pi (condition 4.1), got |n| = {theta!r}")
    if abs(n @ I_HAT) > 1e-9 * max(1.0, theta):
        raise ValueError(f"rotvec must be orthogonal to î (condition 4.1), got n · î = {n @ I_HAT!r}")
    if not D > 0 or not radius > 0:
        raise ValueError("D and radius must be positive")
    m = np.cross(I_HAT, n / theta)
    eps1 = (np.pi - theta) / 2
    u2 = min(eps1, eps1 + theta - np.pi / 2)
    eps2 = u2 / 2
    point = lambda e: radius * (np.cos(e) * m + np.sin(e) * I_HAT)
    return point(eps1 - eps2), point(eps1), point(eps1 + eps2)



def points_in_rotation_plane(rotvec, angles, radius: float = 1.0) -> np.ndarray:
    """Points ``radius (cos ε m + sin ε î)`` ``(len(angles), 3)`` at the angles ``ε`` (radians) from
    ``m = î × n / |n|`` towards ``î``, in the plane orthogonal to the rotation vector ``n`` (which
    must be orthogonal to ``î``): the parametrisation of the proofs of Propositions 4.2 and 4.3, in
    which the rotation by ``n`` adds ``|n|`` to every angle (:func:`rotation_plane_coordinates` reads
    the coordinates back)."""
    n = np.asarray(rotvec, dtype=float)
    theta = float(np.linalg.norm(n))
    if n.shape != (3,) or not theta > 0 or abs(n @ I_HAT) > 1e-9 * theta:
        raise ValueError(f"rotvec must be a non-zero 3-vector orthogonal to î, got {rotvec!r}")
    if not radius > 0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    m = np.cross(I_HAT, n / theta)
    e = np.asarray(angles, dtype=float).reshape(-1, 1)
    return radius * (np.cos(e) * m + np.sin(e) * I_HAT)

def rotation_plane_coordinates(x, rotvec) -> tuple:
    """The coordinates ``(x · m, x · î)`` of ``x`` in the plane orthogonal to the rotation vector
    ``n`` (which must be orthogonal to ``î``): along ``m = î × n / |n|`` and along ``î`` (the depth),
    the axes of Proposition 4.3's figure, in which the points of :func:`prop43_counterexample` and
    their images under the rotation lie. Vectorised over leading dimensions of ``(..., 3)`` arrays."""
    n = np.asarray(rotvec, dtype=float)
    theta = float(np.linalg.norm(n))
    if n.shape != (3,) or not theta > 0 or abs(n @ I_HAT) > 1e-9 * theta:
        raise ValueError(f"rotvec must be a non-zero 3-vector orthogonal to î, got {rotvec!r}")
    m = np.cross(I_HAT, n / theta)
    x = np.asarray(x, dtype=float)
    return x @ m, x @ I_HAT
