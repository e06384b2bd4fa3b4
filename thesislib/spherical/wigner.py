"""Wigner's small d matrices, computed in float64.

``d^l_{mn}(beta) = <l m| exp(-i beta J_y) |l n>`` with ``m, n = -l..l`` (rows and columns in that
order), the convention of Wigner's D matrices ``D^l_{mn}(alpha, beta, gamma) = exp(-i m alpha)
d^l_{mn}(beta) exp(-i n gamma)`` used throughout :mod:`thesislib.spherical`. ``-i J_y`` is a real
antisymmetric matrix, so ``d^l`` is the matrix exponential (scipy's) of a real matrix: real,
orthogonal, and accurate to machine precision at the degrees used here.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..arguments import integer


def _minus_i_jy(l: int) -> np.ndarray:
    m = np.arange(-l, l)
    raise_ = np.sqrt(l * (l + 1) - m * (m + 1.0))  # <m+1| J+ |m>
    a = np.zeros((2 * l + 1, 2 * l + 1))
    a[np.arange(1, 2 * l + 1), np.arange(2 * l)] = raise_  # J+ (below the diagonal: row m+1, column m)
    return -(a - a.T) / 2  # -i J_y = -(J+ - J-) / 2


def wigner_d(l: int, beta) -> np.ndarray:
    """``d^l(beta)``: ``(2l+1, 2l+1)`` for a scalar ``beta``, ``(..., 2l+1, 2l+1)`` for an array."""
    integer("l", l, low=0)
    beta = np.asarray(beta, float)
    generator = _minus_i_jy(int(l))
    flat = np.array([expm(b * generator) for b in beta.reshape(-1)])
    return flat.reshape(beta.shape + generator.shape)


def wigner_d_table(L: int, beta) -> np.ndarray:
    """All degrees ``l < L`` at the angles ``beta`` ``(J,)``, zero-padded: ``(L, J, 2L-1, 2L-1)``, with
    ``m`` and ``n`` at indices ``m + L - 1`` and ``n + L - 1``."""
    beta = np.asarray(beta, float).reshape(-1)
    table = np.zeros((L, len(beta), 2 * L - 1, 2 * L - 1))
    for l in range(L):
        s = slice(L - 1 - l, L + l)
        table[l, :, s, s] = wigner_d(l, beta)
    return table
