"""The benchmark network of ``bench_spherical.py`` built on e3nn's primitives, the maintained peer.

``S2Conv(1, c, 16, 8)`` → ReLU → ``SO3Conv(c, c, 8, 4)``, as e3nn builds an S² CNN (its s2cnn
example): ``FromS2Grid`` takes the 32 × 32 image to real spherical-harmonic coefficients up to
degree 7; the kernel, the same points as ours near the north pole (S²) and near the identity
(SO(3)), is turned into the weights of an ``o3.Linear`` from the S² irreps (or SO(3) irreps) to
the SO(3) irreps; ``SO3Grid(lmax, b, aspect_ratio=1)`` evaluates the result on the same 16³ (then
8³) grid of rotations as ours and analyses the ReLU's output back to degree 3. A bias per output
channel on the grid, as ours, so both networks have the same parameters.

e3nn's layout and conventions differ from ours (real spherical harmonics, its own order of the
grid's axes and of the rotation's angles), so its outputs are not ours entry by entry; the test
is one of cost, at the same sizes, band limits, grids and parameter counts (checked in
:func:`check_same_sizes`). e3nn is a benchmark-only extra (``pip install -r benchmarks/requirements.txt``;
``make bench`` does it).

One difference of method, which is what the benchmark measures: e3nn evaluates the first layer's
680 real coefficients per channel on the 16³ grid with one unfactorised 680 x 4096 matrix product,
where ours takes the polar sum first, then a 240 x 256 product per polar angle; both analyse the
second layer's input with one dense matrix (4096 x 84 for e3nn, 4096 x 88 for ours).
"""

from __future__ import annotations

import math

import torch
from e3nn import o3
from torch import nn

from thesislib.spherical.grid import s2_near_identity_grid, so3_near_identity_grid


def s2_irreps(lmax: int) -> o3.Irreps:
    return o3.Irreps([(1, (l, 1)) for l in range(lmax + 1)])


def so3_irreps(lmax: int) -> o3.Irreps:
    return o3.Irreps([(2 * l + 1, (l, 1)) for l in range(lmax + 1)])


def _flat_wigner(lmax: int, alpha, beta, gamma) -> torch.Tensor:
    return torch.cat([(2 * l + 1) ** 0.5 * o3.wigner_D(l, alpha, beta, gamma).flatten(-2) for l in range(lmax + 1)], -1)


class E3nnS2Conv(nn.Module):
    """S² grid ``(B, f_in, 2 b_in, 2 b_in)`` to SO(3) grid ``(B, f_out, 2 b_out, 2 b_out, 2 b_out)``."""

    def __init__(self, f_in: int, f_out: int, b_in: int, b_out: int):
        super().__init__()
        lmax = b_out - 1
        beta, alpha = (torch.as_tensor(v, dtype=torch.float32) for v in s2_near_identity_grid())
        self.from_s2 = o3.FromS2Grid((2 * b_in, 2 * b_in), lmax)
        self.register_buffer("Y", o3.spherical_harmonics_alpha_beta(range(lmax + 1), alpha, beta, normalization="component"))
        self.weight = nn.Parameter(torch.randn(f_in, f_out, len(beta)))
        self.bias = nn.Parameter(torch.zeros(f_out))
        self.linear = o3.Linear(s2_irreps(lmax), so3_irreps(lmax), f_in=f_in, f_out=f_out, internal_weights=False)
        self.grid = o3.SO3Grid(lmax, b_out, aspect_ratio=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        psi = torch.einsum("ni,xyn->xyi", self.Y, self.weight) / math.sqrt(self.Y.shape[0])
        return self.grid.to_grid(self.linear(self.from_s2(x), weight=psi)) + self.bias.view(1, -1, 1, 1, 1)


class E3nnSO3Conv(nn.Module):
    """SO(3) grid ``(B, f_in, (2 b_in)^3)`` to ``(B, f_out, (2 b_out)^3)``."""

    def __init__(self, f_in: int, f_out: int, b_in: int, b_out: int):
        super().__init__()
        lmax = b_out - 1
        alpha, beta, gamma = (torch.as_tensor(v, dtype=torch.float32) for v in so3_near_identity_grid())
        self.analysis = o3.SO3Grid(lmax, b_in, aspect_ratio=1)  # degree <= lmax from the finer grid
        self.register_buffer("D", _flat_wigner(lmax, alpha, beta, gamma))
        self.weight = nn.Parameter(torch.randn(f_in, f_out, len(alpha)))
        self.bias = nn.Parameter(torch.zeros(f_out))
        self.linear = o3.Linear(so3_irreps(lmax), so3_irreps(lmax), f_in=f_in, f_out=f_out, internal_weights=False)
        self.grid = o3.SO3Grid(lmax, b_out, aspect_ratio=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        psi = torch.einsum("ni,xyn->xyi", self.D, self.weight) / math.sqrt(self.D.shape[0])
        return self.grid.to_grid(self.linear(self.analysis.from_grid(x), weight=psi)) + self.bias.view(1, -1, 1, 1, 1)


def check_same_sizes(ours: nn.Module, theirs: nn.Module, x: torch.Tensor) -> None:
    """Both networks: the same parameter count and the same output shape on ``x``."""
    count = lambda net: sum(p.numel() for p in net.parameters())
    if count(ours) != count(theirs):
        raise AssertionError(f"parameter counts differ: ours {count(ours)}, e3nn {count(theirs)}")
    with torch.no_grad():
        a = ours[1](torch.relu(ours[0](x)))
        b = theirs[1](torch.relu(theirs[0](x)))
    if a.shape != b.shape:
        raise AssertionError(f"output shapes differ: ours {tuple(a.shape)}, e3nn {tuple(b.shape)}")
