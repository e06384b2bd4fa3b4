"""Fourier transforms on S² and SO(3) on the grids of :mod:`thesislib.spherical.grid`, on torch.

Spectra are zero-padded complex tensors: an S² spectrum of band limit ``L`` is ``(..., L, 2L-1)``
(degree ``l``, order ``m`` at index ``m + L - 1``), an SO(3) spectrum ``(..., L, 2L-1, 2L-1)``
(``l``, ``m``, ``n``). Conventions:

- S²: ``f(x) = sum_lm f_lm Y_lm(x)`` with orthonormal ``Y_lm(beta, alpha) = sqrt((2l+1)/(4 pi))
  exp(i m alpha) d^l_{m0}(beta)`` (Condon–Shortley phase), ``f_lm = int f conj(Y_lm)``.
- SO(3): ``f(R) = sum_l (2l+1)/(8 pi^2) sum_mn f^l_mn D^l_mn(R)``, ``f^l_mn = int f conj(D^l_mn) dR``
  with the Haar measure ``dalpha sin(beta) dbeta dgamma`` (total ``8 pi^2``).

The azimuthal sums are FFTs (torch.fft); the polar sums are products with tables of Wigner d
matrices precomputed in float64 (:class:`Tables`), cast to the signal's precision.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch

from .grid import check_bandwidth, quadrature_weights, s2_grid
from .wigner import wigner_d_table


@lru_cache(maxsize=None)
def _tables(b: int, L: int) -> dict[str, np.ndarray]:
    beta, _ = s2_grid(b)
    d = wigner_d_table(L, beta)  # (L, J, M, M)
    K = 2 * b
    w = quadrature_weights(b)
    l = np.arange(L).reshape(-1, 1, 1, 1)
    centre = L - 1
    return {
        # f_lm = sum_j s2_analysis[l, j, m] * FFT_alpha(f)[j, m]
        "s2_analysis": (np.sqrt((2 * l[..., 0] + 1) / (4 * np.pi)) * (w * 2 * np.pi / K)[None, :, None]
                        * d[:, :, :, centre]),
        # f(beta_j, .) = IFFT_alpha( sum_l s2_synthesis[l, j, m] f_lm )
        "s2_synthesis": np.sqrt((2 * l[..., 0] + 1) / (4 * np.pi)) * d[:, :, :, centre],
        # f^l_mn = sum_j so3_analysis[l, j, m, n] * sum_{k,i} f[j, k, i] exp(+i (m alpha_k + n gamma_i))
        "so3_analysis": (w * (2 * np.pi / K) ** 2)[None, :, None, None] * d,
        # f[j, k, i] = sum_mn exp(-i (m alpha_k + n gamma_i)) sum_l so3_synthesis[l, j, m, n] f^l_mn
        "so3_synthesis": (2 * l + 1) / (8 * np.pi ** 2) * d,
        # the same without the (2l+1)/(8 pi^2) factor, for sums of conj(D) (the S² convolution)
        "d": d,
    }


def _table(name: str, b: int, L: int, like: torch.Tensor, half: bool = False) -> torch.Tensor:
    """Table ``name`` as a complex tensor of ``like``'s precision on its device (``half``: orders
    ``n >= 0`` of the last axis only); cached, since every forward pass uses it."""
    double = like.dtype in (torch.float64, torch.complex128)
    return _cached_table(name, b, L, torch.complex128 if double else torch.complex64, str(like.device), half)


@lru_cache(maxsize=None)
def _cached_table(name, b, L, dtype, device, half) -> torch.Tensor:
    table = _tables(b, L)[name]
    table = table[..., L - 1:] if half else table
    return torch.from_numpy(np.ascontiguousarray(table)).to(device=device, dtype=dtype)


def _check(L: int, b: int) -> None:
    check_bandwidth("L", L)
    check_bandwidth("b", b)
    if L > b:
        raise ValueError(f"the band limit L must be at most the grid's bandwidth b; got L={L}, b={b}")


def _orders(L: int, K: int) -> torch.Tensor:
    """FFT bins of the orders ``m = -(L-1) .. L-1`` on ``K`` samples."""
    return torch.arange(-(L - 1), L) % K


def _signed_rows(Y: torch.Tensor, L: int, dim: int) -> torch.Tensor:
    """Rows ``m = -(L-1) .. L-1`` (in that order) of an FFT along ``dim``, by slicing (no scatter)."""
    K = Y.shape[dim]
    return torch.cat([Y.narrow(dim, K - L + 1, L - 1), Y.narrow(dim, 0, L)], dim=dim)


def _grid_from_half(G: torch.Tensor, K: int) -> torch.Tensor:
    """``sum_{m,n} G_mn exp(+i (m alpha_k + n gamma_i))`` on a ``K`` × ``K`` grid, for ``G`` given at
    ``m = -(L-1) .. L-1`` and ``n = 0 .. L-1`` (``(..., 2L-1, L)``) and Hermitian
    (``G_{-m,-n} = conj(G_mn)``, as for every real signal): a real inverse FFT."""
    L = G.shape[-1]
    rows = torch.cat([G[..., L - 1:, :], G.new_zeros(G.shape[:-2] + (K - 2 * L + 1, L)), G[..., :L - 1, :]], dim=-2)
    full = torch.cat([rows, rows.new_zeros(rows.shape[:-1] + (K // 2 + 1 - L,))], dim=-1)
    return torch.fft.irfft2(full, s=(K, K), dim=(-2, -1), norm="forward")


def s2_analysis(x: torch.Tensor, L: int) -> torch.Tensor:
    """Spectrum ``(..., L, 2L-1)`` of real S² signals ``x`` ``(..., 2b, 2b)`` (``beta``, ``alpha``)."""
    b = x.shape[-1] // 2
    if x.shape[-2:] != (2 * b, 2 * b) or b < 1:
        raise ValueError(f"x must end with (2b, 2b) = (beta, alpha); got {tuple(x.shape)}")
    _check(L, b)
    Y = torch.fft.rfft(x, dim=-1)[..., :L]  # m = 0 .. L-1; a real signal has X_{-m} = conj(X_m)
    X = torch.cat([Y[..., 1:].flip(-1).conj(), Y], dim=-1)  # (..., J, M)
    return torch.einsum("...jm,ljm->...lm", X, _table("s2_analysis", b, L, x))


def s2_synthesis(coefficients: torch.Tensor, b: int) -> torch.Tensor:
    """S² signals ``(..., 2b, 2b)`` (real part) of spectra ``(..., L, 2L-1)``."""
    L = coefficients.shape[-2]
    _check(L, b)
    G = torch.einsum("...lm,ljm->...jm", coefficients, _table("s2_synthesis", b, L, coefficients))
    full = G.new_zeros(G.shape[:-1] + (2 * b,))
    full[..., _orders(L, 2 * b)] = G
    return torch.fft.ifft(full, dim=-1, norm="forward").real


def so3_analysis(x: torch.Tensor, L: int) -> torch.Tensor:
    """Spectrum ``(..., L, 2L-1, 2L-1)`` of real SO(3) signals ``x`` ``(..., 2b, 2b, 2b)`` (``beta``, ``alpha``, ``gamma``)."""
    b = x.shape[-1] // 2
    if x.shape[-3:] != (2 * b,) * 3 or b < 1:
        raise ValueError(f"x must end with (2b, 2b, 2b) = (beta, alpha, gamma); got {tuple(x.shape)}")
    _check(L, b)
    # rfft2 gives sum x exp(-i (m alpha + n gamma)) for n >= 0; we need the + sign: its conjugate,
    # and for n < 0 the value at (-m, -n)
    rows = _signed_rows(torch.fft.rfft2(x, dim=(-2, -1))[..., :L], L, dim=-2)  # (..., J, M, L): m, n >= 0
    X = torch.cat([rows.flip(-2)[..., 1:].flip(-1), rows.conj().resolve_conj()], dim=-1)  # (..., J, M, M)
    return torch.einsum("...jmn,ljmn->...lmn", X, _table("so3_analysis", b, L, x))


def so3_synthesis_half(coefficients: torch.Tensor, b: int, conjugate: bool = False) -> torch.Tensor:
    """SO(3) signals ``(..., 2b, 2b, 2b)`` of spectra given for ``n >= 0`` only (``(..., L, 2L-1, L)``;
    the rest follows from the signal being real). ``conjugate=False``: the inverse transform,
    ``sum_l (2l+1)/(8 pi^2) sum_mn c^l_mn D^l_mn(R)``; ``conjugate=True``: ``sum_lmn c^l_mn
    conj(D^l_mn(R))``, the form an S² convolution's output takes."""
    L = coefficients.shape[-3]
    _check(L, b)
    table = _table("d" if conjugate else "so3_synthesis", b, L, coefficients, half=True)
    G = torch.einsum("...lmn,ljmn->...jmn", coefficients, table)
    # D^l_mn = exp(-i m alpha) d^l_mn exp(-i n gamma): for a real signal sum G exp(-i ...) = sum conj(G) exp(+i ...)
    return _grid_from_half(G if conjugate else G.conj(), 2 * b)


def so3_synthesis(coefficients: torch.Tensor, b: int) -> torch.Tensor:
    """Real SO(3) signals ``(..., 2b, 2b, 2b)`` of full spectra ``(..., L, 2L-1, 2L-1)``."""
    L = coefficients.shape[-3]
    return so3_synthesis_half(coefficients[..., L - 1:], b)


def wigner_D_at(L: int, alpha, beta, gamma) -> np.ndarray:
    """``D^l_mn`` at rotations given by ZYZ angles ``(P,)``, zero-padded: complex ``(P, L, 2L-1, 2L-1)``."""
    alpha, beta, gamma = (np.asarray(x, float).reshape(-1) for x in (alpha, beta, gamma))
    d = wigner_d_table(L, beta).transpose(1, 0, 2, 3)  # (P, L, M, M)
    m = np.arange(-(L - 1), L)
    phase = np.exp(-1j * (m[None, :, None] * alpha[:, None, None] + m[None, None, :] * gamma[:, None, None]))
    return d * phase[:, None]


def spherical_harmonics_at(L: int, beta, alpha) -> np.ndarray:
    """``Y_lm`` at points ``(P,)``, zero-padded: complex ``(P, L, 2L-1)``."""
    d = wigner_d_table(L, np.asarray(beta, float).reshape(-1))[..., L - 1]  # (L, P, M): d^l_{m0}
    l = np.arange(L).reshape(-1, 1, 1)
    m = np.arange(-(L - 1), L)
    y = np.sqrt((2 * l + 1) / (4 * np.pi)) * d * np.exp(1j * m[None, None, :] * np.asarray(alpha, float).reshape(1, -1, 1))
    return y.transpose(1, 0, 2)


def so3_integrate(x: torch.Tensor) -> torch.Tensor:
    """``int_SO(3) x(R) dR / (8 pi^2)`` of SO(3) signals ``(..., 2b, 2b, 2b)``: the mean over the group,
    with the quadrature weights of the polar angle."""
    b = x.shape[-1] // 2
    if x.shape[-3:] != (2 * b,) * 3 or b < 1:
        raise ValueError(f"x must end with (2b, 2b, 2b); got {tuple(x.shape)}")
    w = torch.as_tensor(quadrature_weights(b) / 2.0, dtype=x.dtype, device=x.device)  # sums to 1
    return torch.einsum("...jki,j->...", x, w) / (2 * b) ** 2
