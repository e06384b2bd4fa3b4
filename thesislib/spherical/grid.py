"""Sampling grids of the sphere S² and of the rotation group SO(3), their quadrature weights, and
the rotations they stand for (Cohen et al.'s spherical CNNs, thesis Sections 2.4 and 4.4).

Conventions (those of Cohen et al.): a point of S² is ``(beta, alpha)``, polar angle and azimuth,
``x = (sin b cos a, sin b sin a, cos b)``; a rotation is ``(alpha, beta, gamma)`` in ZYZ Euler
angles, ``R = Rz(alpha) Ry(beta) Rz(gamma)``, so ``R e_z`` is the point ``(beta, alpha)``. S² signals
are arrays ``(..., beta, alpha)``; SO(3) signals ``(..., beta, alpha, gamma)``.

The grid of bandwidth ``b`` has ``2b`` polar angles ``beta_j = pi (2j + 1) / (4b)`` (never a pole)
and ``2b`` azimuths ``alpha_k = 2 pi k / (2b)``. With the weights of :func:`quadrature_weights` it
integrates exactly every product of two band-limited signals of bandwidth ``b``, which is what makes
the transforms of :mod:`thesislib.spherical.transforms` invertible.
"""

from __future__ import annotations

import numpy as np

from ..arguments import integer


def check_bandwidth(name: str, b) -> int:
    return integer(name, b, low=1)


def s2_grid(b: int) -> tuple[np.ndarray, np.ndarray]:
    """``(beta, alpha)``: the ``2b`` polar angles and ``2b`` azimuths of the grid of bandwidth ``b``."""
    b = check_bandwidth("b", b)
    j = np.arange(2 * b)
    return np.pi * (2 * j + 1) / (4 * b), 2 * np.pi * j / (2 * b)


def so3_grid(b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(beta, alpha, gamma)`` of the SO(3) grid of bandwidth ``b`` (``gamma`` sampled as ``alpha``)."""
    beta, alpha = s2_grid(b)
    return beta, alpha, alpha.copy()


def quadrature_weights(b: int) -> np.ndarray:
    """Weights ``w_j`` of the polar angles: ``sum_j w_j g(beta_j)`` equals ``int_0^pi g(beta) sin(beta) dbeta``
    for ``g`` a trigonometric polynomial of degree below ``2b`` (Driscoll and Healy's weights for
    this grid, as used by Kostelec and Rockmore's SO(3) transform)."""
    b = check_bandwidth("b", b)
    beta, _ = s2_grid(b)
    k = np.arange(b)
    return (2.0 / b) * np.sin(beta) * (np.sin(np.outer(beta, 2 * k + 1)) / (2 * k + 1)).sum(axis=1)


def rotation_zyz(alpha, beta, gamma) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of ZYZ Euler angles."""
    alpha, beta, gamma = np.broadcast_arrays(*(np.asarray(x, float) for x in (alpha, beta, gamma)))

    def rz(t):
        c, s, o, z = np.cos(t), np.sin(t), np.ones_like(t), np.zeros_like(t)
        return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)

    def ry(t):
        c, s, o, z = np.cos(t), np.sin(t), np.ones_like(t), np.zeros_like(t)
        return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)

    return rz(alpha) @ ry(beta) @ rz(gamma)


def euler_zyz(matrices) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZYZ Euler angles ``(alpha, beta, gamma)`` of rotation matrices ``(..., 3, 3)``: the inverse of
    :func:`rotation_zyz` (``beta`` in ``[0, pi]``; at ``beta`` = 0 or pi, ``gamma`` is set to 0)."""
    r = np.asarray(matrices, float)
    beta = np.arccos(np.clip(r[..., 2, 2], -1.0, 1.0))
    sin_beta = np.sin(beta)
    regular = sin_beta > 1e-9
    # at beta = 0, R = Rz(alpha + gamma); at beta = pi, R = Rz(alpha) Ry(pi) Rz(gamma): gamma = 0 there
    pole = np.where(r[..., 2, 2] > 0, np.arctan2(r[..., 1, 0], r[..., 0, 0]), np.arctan2(-r[..., 1, 0], -r[..., 0, 0]))
    alpha = np.where(regular, np.arctan2(r[..., 1, 2], r[..., 0, 2]), pole)
    gamma = np.where(regular, np.arctan2(r[..., 2, 1], -r[..., 2, 0]), 0.0)
    return alpha, beta, gamma


def s2_points(beta, alpha) -> np.ndarray:
    """Unit vectors ``(..., 3)`` of polar angle ``beta`` and azimuth ``alpha``."""
    beta, alpha = np.broadcast_arrays(np.asarray(beta, float), np.asarray(alpha, float))
    return np.stack([np.sin(beta) * np.cos(alpha), np.sin(beta) * np.sin(alpha), np.cos(beta)], axis=-1)


def s2_near_identity_grid(max_beta: float = np.pi / 8, n_alpha: int = 6, n_beta: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Kernel points ``(beta, alpha)`` of an S² convolution: the north pole and ``n_beta`` rings of
    ``n_alpha`` points up to ``max_beta`` from it (a localised kernel, as Cohen et al. use)."""
    rings = np.arange(1, n_beta + 1) * max_beta / n_beta
    beta = np.concatenate([[0.0], np.repeat(rings, n_alpha)])
    alpha = np.concatenate([[0.0], np.tile(2 * np.pi * np.arange(n_alpha) / n_alpha, n_beta)])
    return beta, alpha


def so3_near_identity_grid(max_beta: float = np.pi / 8, n_alpha: int = 6, n_beta: int = 1,
                           max_gamma: float = np.pi / 4, n_gamma: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kernel points ``(alpha, beta, gamma)`` of an SO(3) convolution near the identity: rotations
    ``Rz(a) Ry(b) Rz(-a + g)`` whose axis tilts by ``b`` up to ``max_beta`` and that turn by ``g`` in
    ``[-max_gamma, max_gamma]`` about it; ``b = 0`` gives the rotations about ``z`` alone."""
    gammas = np.linspace(-max_gamma, max_gamma, n_gamma) if n_gamma > 1 else np.zeros(1)
    points = [(0.0, 0.0, g) for g in gammas]
    for b in np.arange(1, n_beta + 1) * max_beta / n_beta:
        for a in 2 * np.pi * np.arange(n_alpha) / n_alpha:
            points += [(a, b, -a + g) for g in gammas]
    alpha, beta, gamma = (np.array(x) for x in zip(*points))
    return alpha, beta, gamma
