"""A straightforward reference implementation of the S² and SO(3) convolutions: every azimuthal
sum is a product with a dense matrix of complex exponentials instead of an FFT, on the same padded
spectra, complex tables included (it is not e3nn's method, which ``benchmarks/e3nn_network.py``
builds). It computes the same function as :mod:`thesislib.spherical.layers` (a test checks it) and is the baseline of
``benchmarks/bench_spherical.py``.
"""

from __future__ import annotations

import numpy as np
import torch

from .layers import S2Conv, SO3Conv
from .transforms import transform_table


def _exponentials(L: int, K: int, sign: float, like: torch.Tensor) -> torch.Tensor:
    """``exp(sign i m t_k)``: ``(K, 2L-1)`` for ``t_k = 2 pi k / K``."""
    m = np.arange(-(L - 1), L)
    t = 2 * np.pi * np.arange(K) / K
    e = np.exp(sign * 1j * np.outer(t, m))
    return torch.from_numpy(e).to(device=like.device, dtype=torch.complex128 if like.dtype in (torch.float64, torch.complex128)
                                   else torch.complex64)


class DenseS2Conv(S2Conv):
    full_spectrum = True

    def forward(self, x):
        b, L = self.b_in, self.b_out
        X = torch.einsum("...jk,km->...jm", x.to(_exponentials(L, 2 * b, -1, x).dtype), _exponentials(L, 2 * b, -1, x))
        f = torch.einsum("...jm,ljm->...lm", X, transform_table("s2_analysis", b, L, x))
        h = torch.einsum("bilm,ioln->bolmn", f, self.kernel_spectrum(f.dtype))
        G = torch.einsum("...lmn,ljmn->...jmn", h, transform_table("d", L, L, h))
        e = _exponentials(L, 2 * L, +1, x)
        out = torch.einsum("...jmn,km,in->...jki", G, e, e).real
        return out if self.bias is None else out + self.bias.view(1, -1, 1, 1, 1)


class DenseSO3Conv(SO3Conv):
    full_spectrum = True

    def forward(self, x):
        b, L = self.b_in, self.b_out
        e_in = _exponentials(L, 2 * b, +1, x)
        X = torch.einsum("...jki,km,in->...jmn", x.to(e_in.dtype), e_in, e_in)
        f = torch.einsum("...jmn,ljmn->...lmn", X, transform_table("so3_analysis", b, L, x))
        h = torch.einsum("bilmn,iolkn->bolmk", f, self.kernel_spectrum(f.dtype))
        G = torch.einsum("...lmn,ljmn->...jmn", h, transform_table("so3_synthesis", L, L, h))
        e = _exponentials(L, 2 * L, -1, x)
        out = torch.einsum("...jmn,km,in->...jki", G, e, e).real
        return out if self.bias is None else out + self.bias.view(1, -1, 1, 1, 1)
