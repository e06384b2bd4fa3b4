"""Fourier transforms on S² and SO(3) on the grids of :mod:`thesislib.spherical.grid`, on torch.

Spectra are zero-padded complex tensors: an S² spectrum of band limit ``L`` is ``(..., L, 2L-1)``
(degree ``l``, order ``m`` at index ``m + L - 1``), an SO(3) spectrum ``(..., L, 2L-1, 2L-1)``
(``l``, ``m``, ``n``). Conventions:

- S²: ``f(x) = sum_lm f_lm Y_lm(x)`` with orthonormal ``Y_lm(beta, alpha) = sqrt((2l+1)/(4 pi))
  exp(i m alpha) d^l_{m0}(beta)`` (Condon–Shortley phase), ``f_lm = int f conj(Y_lm)``.
- SO(3): ``f(R) = sum_l (2l+1)/(8 pi^2) sum_mn f^l_mn D^l_mn(R)``, ``f^l_mn = int f conj(D^l_mn) dR``
  with the Haar measure ``dalpha sin(beta) dbeta dgamma`` (total ``8 pi^2``).

The azimuthal sums are FFTs (torch.fft), or, where the band limit is low for the grid, one real
matrix product (:data:`DENSE_ENTRIES`; the SO(3) analysis then folds the polar sum in too): on a
CPU, for grids of 16 samples, a matrix product beats an FFT most of whose outputs are thrown away
(and whose backward pass pads them back with zeros). The polar sums are products with tables of
Wigner d matrices precomputed in float64, cast to the signal's precision. The tables are real,
so a polar sum is one batched real product per order over the real and imaginary parts of the
spectrum (:func:`_polar_sum`), on contiguous operands: a complex einsum with a complex copy of the
table did four times the arithmetic, and torch's CPU kernel copied each matrix of its batch
(hundreds of small copies per training step of the benchmark network; its profile is what
``benchmarks/bench_spherical.py`` improves on).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch

from .grid import check_bandwidth, quadrature_weights, s2_grid, so3_grid
from .wigner import wigner_d_table

# Transforms on grids of at most DENSE_GRID samples per angle whose matrix has at most
# DENSE_ENTRIES entries are one real matrix product (measured faster than FFTs on the CPU for the
# 16-sample grids of notebook 05); larger ones use FFTs over the azimuthal angles.
DENSE_GRID = 16
DENSE_ENTRIES = 2 ** 21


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


def transform_table(name: str, b: int, L: int, like: torch.Tensor, half: bool = False) -> torch.Tensor:
    """Table ``name`` as a complex tensor of ``like``'s precision on its device (``half``: orders
    ``n >= 0`` of the last axis only), for the dense reference (:mod:`thesislib.spherical.dense`);
    cached, since every forward pass uses it."""
    double = like.dtype in (torch.float64, torch.complex128)
    return _cached_table(name, b, L, torch.complex128 if double else torch.complex64, str(like.device), half)


@lru_cache(maxsize=None)
def _cached_table(name, b, L, dtype, device, half) -> torch.Tensor:
    table = _tables(b, L)[name]
    table = table[..., L - 1:] if half else table
    return torch.from_numpy(np.ascontiguousarray(table)).to(device=device, dtype=dtype)


@lru_cache(maxsize=None)
def _batched_table(name: str, b: int, L: int, dtype, device: str, half: bool, over: str) -> torch.Tensor:
    """Real table ``name`` ``(L, J, *orders)`` laid out for :func:`_polar_sum`: ``(orders, K, K_out)``
    with the orders flattened, summed over ``over`` (``"j"``: analysis, out ``l``; ``"l"``: synthesis, out ``j``)."""
    table = _tables(b, L)[name]
    table = table[..., L - 1:] if half else table
    table = np.moveaxis(table, (0, 1), (-1, -2) if over == "j" else (-2, -1))
    table = table.reshape(-1, *table.shape[-2:])
    return torch.from_numpy(np.ascontiguousarray(table)).to(device=device, dtype=dtype)


def _polar_sum(x: torch.Tensor, name: str, b: int, L: int, over: str, orders: int, half: bool = False) -> torch.Tensor:
    """The polar sum of complex spectra ``x`` ``(..., K, *orders)`` (``orders`` axes of orders: 1 on
    S², 2 on SO(3)) with the real table ``name``, over its axis ``over``: ``(..., K_out, *orders)``,
    as one batched real matrix product per order (the real and imaginary parts of ``x`` are rows of
    the same product), on contiguous operands."""
    table = _batched_table(name, b, L, torch.float64 if x.dtype == torch.complex128 else torch.float32,
                           str(x.device), half, over)
    pairs = torch.view_as_real(x.resolve_conj())  # (..., K, *orders, 2)
    lead = pairs.dim() - orders - 2
    order_shape, lead_shape = pairs.shape[lead + 1:lead + 1 + orders], pairs.shape[:lead]
    rows = pairs.permute(*range(lead + 1, lead + 1 + orders), *range(lead), pairs.dim() - 1, lead)
    product = torch.bmm(rows.reshape(table.shape[0], -1, table.shape[1]), table)  # (orders, rows, K_out)
    product = product.reshape(*order_shape, *lead_shape, 2, table.shape[2])
    back = product.permute(*range(orders, orders + lead), orders + lead + 1, *range(orders), orders + lead)
    return torch.view_as_complex(back.contiguous())


def times_pairs(equation: str, x: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
    """``torch.einsum(equation, x, y)`` for complex ``x`` and ``y`` given as real pairs
    (``pairs = view_as_real(y)``, ``(..., 2)``), as one real einsum: with ``x = a + ib`` and
    ``y = c + id``, ``[a, b] @ [[c, d], [-d, c]] = [ac - bd, ad + bc]``."""
    (left, right), out = equation.split("->")[0].split(","), equation.split("->")[1]
    if "y" in equation or "z" in equation:
        raise ValueError(f"equation must not use the letters y and z, which times_pairs adds; got {equation!r}")
    block = torch.stack([pairs, torch.stack([-pairs[..., 1], pairs[..., 0]], -1)], -2)  # (..., 2 (y), 2 (z))
    product = torch.einsum(f"{left}y,{right}yz->{out}z", torch.view_as_real(x.resolve_conj()), block)
    return torch.view_as_complex(product.contiguous())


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


@lru_cache(maxsize=None)
def _half_synthesis_matrix(L: int, K: int, dtype, device: str) -> torch.Tensor:
    """The sum of :func:`_grid_from_half` as a real matrix ``(2 (2L-1) L, K^2)``: for ``G = a + ib``
    (real pairs, ``(m, n, part)`` flattened), ``sum_mn c_n (a_mn cos t - b_mn sin t)`` with
    ``t = m alpha_k + n gamma_i``, ``c_0 = 1`` and ``c_n = 2`` for ``n > 0`` (the orders ``-n``)."""
    m = np.arange(-(L - 1), L)[:, None, None, None]
    n = np.arange(L)[None, :, None, None]
    t = 2 * np.pi * np.arange(K) / K
    angle = m * t[None, None, :, None] + n * t[None, None, None, :]  # (M, N, K, K)
    weight = np.where(n == 0, 1.0, 2.0)
    matrix = np.stack([weight * np.cos(angle), -weight * np.sin(angle)], axis=2)  # (M, N, 2, K, K)
    return torch.from_numpy(matrix.reshape(-1, K * K)).to(device=device, dtype=dtype)


def dense_half_synthesis(L: int, K: int) -> bool:
    """Whether :func:`_grid_from_half` at band limit ``L`` on ``K`` x ``K`` is a matrix product."""
    return K <= DENSE_GRID and 2 * (2 * L - 1) * L * K * K <= DENSE_ENTRIES


def _grid_from_half(G: torch.Tensor, K: int) -> torch.Tensor:
    """``sum_{m,n} G_mn exp(+i (m alpha_k + n gamma_i))`` on a ``K`` × ``K`` grid, for ``G`` given at
    ``m = -(L-1) .. L-1`` and ``n = 0 .. L-1`` (``(..., 2L-1, L)``) and Hermitian
    (``G_{-m,-n} = conj(G_mn)``, as for every real signal): a real inverse FFT, or, for grids of
    up to :data:`DENSE_GRID` samples and :data:`DENSE_ENTRIES` matrix entries (``S2Conv(., ., ., 8)``:
    240 x 256), one real
    matrix product (:func:`_half_synthesis_matrix`), which on a CPU saves the zero padding of the
    spectrum and the FFT's own overhead on such small transforms."""
    L = G.shape[-1]
    if dense_half_synthesis(L, K):
        matrix = _half_synthesis_matrix(L, K, torch.float64 if G.dtype == torch.complex128 else torch.float32, str(G.device))
        pairs = torch.view_as_real(G.resolve_conj()).reshape(-1, matrix.shape[0])
        return (pairs @ matrix).reshape(*G.shape[:-2], K, K)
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
    return _polar_sum(X, "s2_analysis", b, L, "j", 1)  # sum_j table[l, j, m] X[..., j, m]


def s2_synthesis(coefficients: torch.Tensor, b: int) -> torch.Tensor:
    """S² signals ``(..., 2b, 2b)`` (real part) of spectra ``(..., L, 2L-1)``."""
    L = coefficients.shape[-2]
    _check(L, b)
    G = _polar_sum(coefficients, "s2_synthesis", b, L, "l", 1)
    full = G.new_zeros(G.shape[:-1] + (2 * b,))
    full[..., _orders(L, 2 * b)] = G
    return torch.fft.ifft(full, dim=-1, norm="forward").real




@lru_cache(maxsize=None)
def _so3_analysis_matrix(b: int, L: int, dtype, device: str) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The SO(3) analysis at band limit ``L`` of real signals on the ``2b``-grid as one real matrix
    ``(8 b^3, 2 V)``: columns ``2v`` and ``2v + 1`` give the real and imaginary parts of the ``v``-th
    of the ``V`` coefficients ``f^l_mn`` with ``|m|, |n| <= l`` and ``n > 0``, or ``n = 0 <= m``.
    The others are zero (``|m|`` or ``|n| > l``) or follow from the signal being real:
    ``f^l_{-m,-n} = (-1)^(m-n) conj(f^l_mn)``, since ``D^l_{-m,-n} = (-1)^(m-n) conj(D^l_mn)``.

    Returns the matrix, the index ``(L (2L-1)^2,)`` of each padded spectrum entry among the ``V``
    (``V``: a zero) and its sign ``(L (2L-1)^2, 2)`` (real, imaginary part)."""
    K, centre = 2 * b, L - 1
    table = _tables(b, L)["so3_analysis"]  # (L, J, M, N)
    beta, alpha, gamma = so3_grid(b)
    l, m, n = (a.ravel() for a in np.meshgrid(np.arange(L), np.arange(-centre, L), np.arange(-centre, L), indexing="ij"))
    valid = (np.abs(m) <= l) & (np.abs(n) <= l)
    kept = valid & ((n > 0) | ((n == 0) & (m >= 0)))
    lv, mv, nv = l[kept], m[kept], n[kept]
    # sum_j table[l, j, m, n] sum_{k, i} x[j, k, i] exp(+i (m alpha_k + n gamma_i))
    phase = np.exp(1j * (mv[None, None, :] * alpha[:, None, None] + nv[None, None, :] * gamma[None, :, None]))  # (K, K, V)
    matrix = table[lv, :, mv + centre, nv + centre].T[:, None, None, :] * phase[None]  # (J, K, K, V)
    pairs = np.stack([matrix.real, matrix.imag], -1).reshape(K ** 3, -1)
    position = {(a, c, d): v for v, (a, c, d) in enumerate(zip(lv, mv, nv))}
    where, sign = np.full(len(l), len(lv)), np.ones((len(l), 2))
    for slot in np.flatnonzero(valid):
        key = (l[slot], m[slot], n[slot])
        if key in position:
            where[slot] = position[key]
        else:  # the mirror of a kept entry
            where[slot] = position[(l[slot], -m[slot], -n[slot])]
            parity = (-1.0) ** (m[slot] - n[slot])
            sign[slot] = parity, -parity
    return (torch.from_numpy(np.ascontiguousarray(pairs)).to(device=device, dtype=dtype),
            torch.from_numpy(where).to(device), torch.from_numpy(sign).to(device=device, dtype=dtype))


def _dense_so3_analysis(x: torch.Tensor, L: int) -> torch.Tensor:
    b = x.shape[-1] // 2
    matrix, where, sign = _so3_analysis_matrix(b, L, x.dtype, str(x.device))
    values = (x.reshape(-1, (2 * b) ** 3) @ matrix).unflatten(-1, (-1, 2))  # (rows, V, 2)
    padded = torch.cat([values, values.new_zeros(len(values), 1, 2)], dim=1)[:, where] * sign  # (rows, L M M, 2)
    return torch.view_as_complex(padded.reshape(*x.shape[:-3], L, 2 * L - 1, 2 * L - 1, 2).contiguous())


def so3_analysis(x: torch.Tensor, L: int) -> torch.Tensor:
    """Spectrum ``(..., L, 2L-1, 2L-1)`` of real SO(3) signals ``x`` ``(..., 2b, 2b, 2b)`` (``beta``, ``alpha``, ``gamma``).

    When the band limit is low for the grid (the matrix of the transform restricted to the
    coefficients that a real signal does not repeat has at most :data:`DENSE_ENTRIES`
    entries, on a grid of at most :data:`DENSE_GRID` samples per angle: ``SO3Conv(., ., 8, 4)`` has
    4096 x 88), the transform is that one real matrix product
    (:func:`_so3_analysis_matrix`), which on a CPU beats a full 2-D
    FFT of which most outputs are thrown away (and whose backward pass pads them back with zeros);
    otherwise FFTs over the azimuthal angles, then the polar sums."""
    b = x.shape[-1] // 2
    if x.shape[-3:] != (2 * b,) * 3 or b < 1:
        raise ValueError(f"x must end with (2b, 2b, 2b) = (beta, alpha, gamma); got {tuple(x.shape)}")
    _check(L, b)
    if not x.is_complex() and 2 * b <= DENSE_GRID and (2 * b) ** 3 * (L * (2 * L - 1) * (2 * L + 1) // 3 + L) <= DENSE_ENTRIES:
        return _dense_so3_analysis(x, L)
    # rfft2 gives sum x exp(-i (m alpha + n gamma)) for n >= 0; we need the + sign: its conjugate,
    # and for n < 0 the value at (-m, -n)
    rows = _signed_rows(torch.fft.rfft2(x, dim=(-2, -1))[..., :L], L, dim=-2)  # (..., J, M, L): m, n >= 0
    X = torch.cat([rows.flip(-2)[..., 1:].flip(-1), rows.conj().resolve_conj()], dim=-1)  # (..., J, M, M)
    return _polar_sum(X, "so3_analysis", b, L, "j", 2)


def so3_synthesis_half(coefficients: torch.Tensor, b: int, conjugate: bool = False) -> torch.Tensor:
    """SO(3) signals ``(..., 2b, 2b, 2b)`` of spectra given for ``n >= 0`` only (``(..., L, 2L-1, L)``;
    the rest follows from the signal being real). ``conjugate=False``: the inverse transform,
    ``sum_l (2l+1)/(8 pi^2) sum_mn c^l_mn D^l_mn(R)``; ``conjugate=True``: ``sum_lmn c^l_mn
    conj(D^l_mn(R))``, the form an S² convolution's output takes."""
    L = coefficients.shape[-3]
    _check(L, b)
    G = _polar_sum(coefficients, "d" if conjugate else "so3_synthesis", b, L, "l", 2, half=True)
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
