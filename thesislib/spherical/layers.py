"""S² and SO(3) convolutions (the thesis's equations (2.2) and (2.3), after Cohen et al.), computed
spectrally with :mod:`thesislib.spherical.transforms`.

A kernel is a set of weights on a few points near the north pole (S²) or near the identity
(SO(3)): ``kappa = sum_p w_p delta_{p}``. The definitions then read

- ``S2Conv``: ``(kappa * f)(R) = int_S² f(t) kappa(R^-1 t) dt = sum_p w_p f(R y_p)``,
- ``SO3Conv``: ``(kappa * f)(R) = int_SO(3) f(Q) kappa(R^-1 Q) dQ = sum_p w_p f(R Q_p)``,

summed over input channels: the kernel applied at rotated points, which is what the tests check
the layers against. In the spectral domain, with ``f`` band-limited to ``L = b_out``,

- ``S2Conv``: ``(kappa * f)(R) = sum_lmn f_lm k_ln conj(D^l_mn(R))`` with ``k_ln = sum_p w_p Y_ln(y_p)``,
- ``SO3Conv``: ``(kappa * f)^l = f^l k^lT`` (a product of ``(2l+1)``-square matrices) with
  ``k^l_kn = sum_p w_p D^l_kn(Q_p)``,

so a layer is an analysis at band limit ``b_out``, a product per degree, and a synthesis on the
output grid of bandwidth ``b_out``. Both are equivariant to rotations: rotating the input signal
rotates the output signal.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from ..arguments import integer
from .grid import check_bandwidth, s2_near_identity_grid, so3_near_identity_grid
from .transforms import s2_analysis, so3_analysis, so3_synthesis_half, spherical_harmonics_at, times_pairs, wigner_D_at


def _check_layer(in_channels, out_channels, b_in, b_out):
    for name, value in (("in_channels", in_channels), ("out_channels", out_channels)):
        integer(name, value, low=1)
    check_bandwidth("b_in", b_in)
    check_bandwidth("b_out", b_out)
    if b_out > b_in:
        raise ValueError(f"b_out must be at most b_in; got b_in={b_in}, b_out={b_out}")


class S2Conv(nn.Module):
    """S² signals ``(B, in_channels, 2 b_in, 2 b_in)`` to SO(3) signals ``(B, out_channels, 2 b_out,
    2 b_out, 2 b_out)``. ``grid`` is the kernel's points ``(beta, alpha)`` (default: the north pole
    and two rings up to pi/8). Output spectra are computed for ``n >= 0`` only, the rest following
    from the output being real."""

    full_spectrum = False  # the dense reference implementation keeps every n

    def __init__(self, in_channels: int, out_channels: int, b_in: int, b_out: int, grid=None, bias: bool = True):
        super().__init__()
        _check_layer(in_channels, out_channels, b_in, b_out)
        self.in_channels, self.out_channels, self.b_in, self.b_out = in_channels, out_channels, b_in, b_out
        beta, alpha = grid if grid is not None else s2_near_identity_grid()
        self.grid = (np.asarray(beta, float), np.asarray(alpha, float))
        n = len(self.grid[0])
        self.weight = nn.Parameter(torch.randn(in_channels, out_channels, n) / math.sqrt(in_channels * n))
        self.bias = nn.Parameter(torch.zeros(out_channels)) if bias else None
        # Y_ln at the kernel points, float64: (P, L, 2L-1) or (P, L, L) for n >= 0, as real and imaginary parts
        y = spherical_harmonics_at(b_out, *self.grid)
        y = y if self.full_spectrum else y[..., b_out - 1:]
        self.register_buffer("kernel_basis", torch.from_numpy(np.stack([y.real, y.imag], -1)), persistent=False)

    def kernel_pairs(self, dtype) -> torch.Tensor:
        """The kernel's spectrum ``k_ln`` as real pairs ``(I, O, L, N, 2)`` (real, imaginary) in the
        real precision of the complex ``dtype``."""
        basis = self.kernel_basis.to(torch.float64 if dtype == torch.complex128 else torch.float32)
        return torch.einsum("iop,plnz->iolnz", self.weight.to(basis.dtype), basis)

    def kernel_spectrum(self, dtype) -> torch.Tensor:
        return torch.view_as_complex(self.kernel_pairs(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() != 4 or x.shape[1] != self.in_channels or x.shape[-2:] != (2 * self.b_in, 2 * self.b_in):
            raise ValueError(f"x must be (batch, {self.in_channels}, {2 * self.b_in}, {2 * self.b_in}); got {tuple(x.shape)}")
        f = s2_analysis(x, self.b_out)  # (B, I, L, M)
        k = self.kernel_pairs(f.dtype)  # (I, O, L, N, 2)
        out = so3_synthesis_half(times_pairs("bilm,ioln->bolmn", f, k), self.b_out, conjugate=True)
        return out if self.bias is None else out + self.bias.view(1, -1, 1, 1, 1)


class SO3Conv(nn.Module):
    """SO(3) signals ``(B, in_channels, 2 b_in, 2 b_in, 2 b_in)`` to ``(B, out_channels, 2 b_out, ...)``.
    ``grid`` is the kernel's rotations ``(alpha, beta, gamma)`` (default: near the identity). Output
    spectra are computed for their second order ``k >= 0`` only, as for :class:`S2Conv`."""

    full_spectrum = False

    def __init__(self, in_channels: int, out_channels: int, b_in: int, b_out: int, grid=None, bias: bool = True):
        super().__init__()
        _check_layer(in_channels, out_channels, b_in, b_out)
        self.in_channels, self.out_channels, self.b_in, self.b_out = in_channels, out_channels, b_in, b_out
        alpha, beta, gamma = grid if grid is not None else so3_near_identity_grid()
        self.grid = tuple(np.asarray(v, float) for v in (alpha, beta, gamma))
        n = len(self.grid[0])
        self.weight = nn.Parameter(torch.randn(in_channels, out_channels, n) / math.sqrt(in_channels * n))
        self.bias = nn.Parameter(torch.zeros(out_channels)) if bias else None
        d = wigner_D_at(b_out, *self.grid)  # (P, L, K, N): K = 2L-1, or L for k >= 0
        d = d if self.full_spectrum else d[:, :, b_out - 1:, :]
        self.register_buffer("kernel_basis", torch.from_numpy(np.stack([d.real, d.imag], -1)), persistent=False)

    def kernel_pairs(self, dtype) -> torch.Tensor:
        """The kernel's spectrum ``k^l_kn`` as real pairs ``(I, O, L, K, N, 2)``."""
        basis = self.kernel_basis.to(torch.float64 if dtype == torch.complex128 else torch.float32)
        return torch.einsum("iop,plknz->iolknz", self.weight.to(basis.dtype), basis)

    def kernel_spectrum(self, dtype) -> torch.Tensor:
        return torch.view_as_complex(self.kernel_pairs(dtype))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = (2 * self.b_in,) * 3
        if x.dim() != 5 or x.shape[1] != self.in_channels or x.shape[-3:] != shape:
            raise ValueError(f"x must be (batch, {self.in_channels}, {', '.join(map(str, shape))}); got {tuple(x.shape)}")
        f = so3_analysis(x, self.b_out)  # (B, I, L, M, N)
        k = self.kernel_pairs(f.dtype)  # (I, O, L, K, N, 2)
        out = so3_synthesis_half(times_pairs("bilmn,iolkn->bolmk", f, k), self.b_out)
        return out if self.bias is None else out + self.bias.view(1, -1, 1, 1, 1)
