"""S² and SO(3) grids, transforms and convolutions against their definitions (thesis (2.2), (2.3))."""

import numpy as np
import pytest
import sympy as sp
import torch
from sympy.physics.quantum.spin import Rotation

from thesislib.spherical import S2Conv, SO3Conv, quadrature_weights, rotation_zyz, s2_grid, so3_grid
from thesislib.spherical.dense import DenseS2Conv, DenseSO3Conv
from thesislib.spherical.grid import euler_zyz, s2_points
from thesislib.spherical.transforms import (s2_analysis, s2_synthesis, so3_analysis, so3_integrate, so3_synthesis,
                                            spherical_harmonics_at, wigner_D_at)
from thesislib.spherical.wigner import wigner_d

# ---------------------------------------------------------------------------- band-limited test signals
# A polynomial of degree < L in the coordinates of x (on S²) or in the entries of R (on SO(3)) is
# band-limited to L: such signals are built and evaluated anywhere without our transforms.


def s2_polynomial(rng, L):
    terms = [(i, j, k, rng.normal()) for i in range(L) for j in range(L) for k in range(L) if i + j + k < L]
    return lambda x: sum(c * x[..., 0] ** i * x[..., 1] ** j * x[..., 2] ** k for i, j, k, c in terms)


def so3_polynomial(rng, degree):
    """A random polynomial of degree ``degree`` (1 or 2) in the entries of R."""
    linear, quadratic = rng.normal(size=(3, 3)), rng.normal(size=(3, 3, 3, 3)) * (degree >= 2)
    return lambda r: np.einsum("...pq,pq->...", r, linear) + np.einsum("...pq,...rs,pqrs->...", r, r, quadratic) + 0.3


def s2_on_grid(f, b):
    beta, alpha = s2_grid(b)
    return f(s2_points(beta[:, None], alpha[None, :]))


def so3_grid_rotations(b):
    beta, alpha, gamma = so3_grid(b)
    return rotation_zyz(alpha[None, :, None], beta[:, None, None], gamma[None, None, :])  # (J, K, K, 3, 3)


# ---------------------------------------------------------------------------- grids and Wigner matrices


def test_grid_is_cohen_et_al():
    beta, alpha = s2_grid(16)
    assert len(beta) == len(alpha) == 32
    assert beta[0] == pytest.approx(np.pi / 64) and beta[-1] == pytest.approx(np.pi - np.pi / 64)
    assert np.allclose(np.diff(alpha), 2 * np.pi / 32) and alpha[0] == 0
    with pytest.raises(ValueError, match="b must be a positive integer"):
        s2_grid(0)


@pytest.mark.parametrize("b", [2, 5, 16])
def test_quadrature_integrates_polynomials_exactly(b):
    beta, _ = s2_grid(b)
    w = quadrature_weights(b)
    for k in range(2 * b):  # cos(k beta) sin(beta) integrates to 2 / (1 - k^2) for even k, 0 for odd
        exact = 0.0 if k % 2 else 2.0 / (1 - k ** 2)
        assert np.dot(w, np.cos(k * beta)) == pytest.approx(exact, abs=1e-12)


@pytest.mark.parametrize("l", [0, 1, 2, 3])
def test_wigner_d_matches_sympy(l):
    for beta in (0.0, 0.4, 2.1):
        ours = wigner_d(l, beta)
        ref = np.array([[complex(sp.N(Rotation.d(l, m, n, beta).doit())).real for n in range(-l, l + 1)]
                        for m in range(-l, l + 1)])
        assert np.allclose(ours, ref, atol=1e-12)


def test_wigner_D_is_a_representation():
    rng = np.random.default_rng(0)
    angles = rng.uniform(0, np.pi, size=(2, 3))
    r1, r2 = rotation_zyz(*angles[0]), rotation_zyz(*angles[1])
    a, b, g = euler_zyz(r1 @ r2)
    D1, D2, D12 = (wigner_D_at(4, *x)[0] for x in (angles[0], angles[1], (a, b, g)))
    for l in range(4):
        s = slice(3 - l, 4 + l)
        assert np.allclose(D1[l][s, s] @ D2[l][s, s], D12[l][s, s], atol=1e-12)


def test_euler_angles_round_trip():
    rng = np.random.default_rng(1)
    angles = np.stack([rng.uniform(0, 2 * np.pi, 50), rng.uniform(0, np.pi, 50), rng.uniform(0, 2 * np.pi, 50)])
    angles[1, :3] = [0.0, np.pi, 1e-12]  # poles
    r = rotation_zyz(*angles)
    assert np.allclose(rotation_zyz(*euler_zyz(r)), r, atol=1e-9)


def test_spherical_harmonics_against_scipy():
    from scipy.special import sph_harm_y

    beta, alpha = np.array([0.3, 1.2, 2.9]), np.array([0.1, 2.0, 5.0])
    ours = spherical_harmonics_at(4, beta, alpha)
    for l in range(4):
        for m in range(-l, l + 1):
            assert np.allclose(ours[:, l, m + 3], sph_harm_y(l, m, beta, alpha), atol=1e-12)


# ---------------------------------------------------------------------------- transforms


def test_s2_round_trip_and_known_coefficient():
    b, L = 8, 8
    f = torch.tensor(s2_on_grid(s2_polynomial(np.random.default_rng(2), L), b))
    spectrum = s2_analysis(f, L)
    assert torch.allclose(s2_synthesis(spectrum, b), f, atol=1e-11)
    # the constant 1 has f_00 = sqrt(4 pi) and nothing else
    one = s2_analysis(torch.ones(2 * b, 2 * b, dtype=torch.float64), L)
    assert one[0, L - 1].real == pytest.approx(np.sqrt(4 * np.pi)) and one.abs().sum() == pytest.approx(np.sqrt(4 * np.pi))
    # spectrum -> grid -> spectrum
    rng = np.random.default_rng(3)
    c = torch.tensor(rng.normal(size=(L, 2 * L - 1)) + 1j * rng.normal(size=(L, 2 * L - 1)))
    m = np.arange(-(L - 1), L)
    mask = torch.tensor(np.abs(m)[None, :] <= np.arange(L)[:, None])
    c = c * mask
    c = (c + torch.flip(c, [-1]).conj() * torch.tensor((-1.0) ** m)) / 2  # the spectrum of a real signal
    assert torch.allclose(s2_analysis(s2_synthesis(c, b), L), c, atol=1e-11)


def test_so3_round_trip_and_integral():
    b, L = 4, 4
    r = so3_grid_rotations(b)
    f = torch.tensor(so3_polynomial(np.random.default_rng(4), 2)(r))
    spectrum = so3_analysis(f, L)
    assert torch.allclose(so3_synthesis(spectrum, b), f, atol=1e-11)
    # the mean over SO(3) is the degree-0 coefficient over 8 pi^2; R's entries average to 0
    assert so3_integrate(f).item() == pytest.approx(spectrum[0, L - 1, L - 1].real.item() / (8 * np.pi ** 2))
    assert so3_integrate(torch.tensor(r[..., 0, 1])).item() == pytest.approx(0.0, abs=1e-12)
    assert so3_integrate(torch.ones(1, 8, 8, 8, dtype=torch.float64)).item() == pytest.approx(1.0)


@pytest.mark.parametrize("b, L", [(4, 4), (8, 4), (8, 8)])
def test_matrix_and_fft_paths_agree(monkeypatch, b, L):
    """Small transforms are real matrix products (transforms.DENSE_ENTRIES); with the threshold at
    0 the same transforms take the FFT path: both must give the same spectra, grids and gradients."""
    import thesislib.spherical.transforms as transforms

    rng = np.random.default_rng(b * 10 + L)
    x = torch.tensor(rng.normal(size=(3, 2 * b, 2 * b, 2 * b)), requires_grad=True)

    def run():
        spectrum = transforms.so3_analysis(x, L)
        grid = transforms.so3_synthesis_half(spectrum[..., L - 1:], b)  # a real signal's half spectrum: Hermitian
        grid_conj = transforms.so3_synthesis_half(spectrum[..., L - 1:], b, conjugate=True)
        gradient, = torch.autograd.grad((grid ** 2).sum() + grid_conj.sum(), x)
        return spectrum, grid, grid_conj, gradient

    dense = run()
    analysis = (2 * b) ** 3 * (L * (2 * L - 1) * (2 * L + 1) // 3 + L)  # entries of each path's matrix
    synthesis = 2 * (2 * L - 1) * L * (2 * b) ** 2
    assert min(analysis, synthesis) <= transforms.DENSE_ENTRIES  # a matrix path ran
    monkeypatch.setattr(transforms, "DENSE_ENTRIES", 0)
    fft = run()
    for a, c in zip(dense, fft):
        torch.testing.assert_close(a, c, rtol=1e-10, atol=1e-10)


def test_transforms_reject_bad_shapes():
    with pytest.raises(ValueError, match="L must be at most"):
        s2_analysis(torch.zeros(8, 8), 5)
    with pytest.raises(ValueError, match="2b, 2b, 2b"):
        so3_analysis(torch.zeros(8, 8, 6), 2)


# ---------------------------------------------------------------------------- the layers


def test_s2conv_equals_its_real_space_definition():
    """(kappa * f)(R) = sum_p w_p f(R y_p), evaluated at every rotation of the output grid."""
    rng = np.random.default_rng(5)
    b_in, b_out = 8, 4
    polys = [s2_polynomial(rng, b_out) for _ in range(2)]
    x = torch.tensor(np.stack([s2_on_grid(p, b_in) for p in polys]))[None]
    layer = S2Conv(2, 3, b_in, b_out).double()
    with torch.no_grad():
        layer.bias.normal_()
    out = layer(x)[0].detach().numpy()
    r = so3_grid_rotations(b_out)
    points = np.einsum("jkiab,pb->jkipa", r, s2_points(*layer.grid))
    w = layer.weight.detach().numpy()
    ref = sum(np.einsum("jkip,op->ojki", p(points), w[i]) for i, p in enumerate(polys))
    assert np.allclose(out, ref + layer.bias.detach().numpy()[:, None, None, None], atol=1e-10)


def test_so3conv_equals_its_real_space_definition():
    """(kappa * f)(R) = sum_p w_p f(R Q_p)."""
    rng = np.random.default_rng(6)
    b_in, b_out = 8, 4
    polys = [so3_polynomial(rng, 2) for _ in range(2)]
    x = torch.tensor(np.stack([p(so3_grid_rotations(b_in)) for p in polys]))[None]
    layer = SO3Conv(2, 2, b_in, b_out, bias=False).double()
    out = layer(x)[0].detach().numpy()
    rq = np.einsum("jkiab,pbc->jkipac", so3_grid_rotations(b_out), rotation_zyz(*layer.grid))
    w = layer.weight.detach().numpy()
    ref = sum(np.einsum("jkip,op->ojki", p(rq), w[i]) for i, p in enumerate(polys))
    assert np.allclose(out, ref, atol=1e-10)


def test_dense_reference_computes_the_same():
    torch.manual_seed(0)
    x = torch.randn(2, 2, 16, 16, dtype=torch.float64)
    a, d = S2Conv(2, 3, 8, 4).double(), DenseS2Conv(2, 3, 8, 4).double()
    d.load_state_dict(a.state_dict())
    assert torch.allclose(a(x), d(x), atol=1e-10)
    y = torch.randn(2, 3, 8, 8, 8, dtype=torch.float64)
    a3, d3 = SO3Conv(3, 2, 4, 3).double(), DenseSO3Conv(3, 2, 4, 3).double()
    d3.load_state_dict(a3.state_dict())
    assert torch.allclose(a3(y), d3(y), atol=1e-10)


def test_exact_equivariance_under_grid_rotations():
    """A rotation about z by one output pixel (two input pixels) rolls the output along alpha."""
    torch.manual_seed(1)
    x = torch.randn(2, 1, 16, 16, dtype=torch.float64)
    s2 = S2Conv(1, 2, 8, 4).double()
    out = s2(x)
    assert torch.allclose(s2(torch.roll(x, 2, dims=-1)), torch.roll(out, 1, dims=-2), atol=1e-10)
    so3 = SO3Conv(2, 2, 4, 2).double()
    out3 = so3(out)
    assert torch.allclose(so3(torch.roll(out, 2, dims=-2)), torch.roll(out3, 1, dims=-2), atol=1e-10)


def test_equivariance_under_random_rotations():
    """Rotate a band-limited input by R0: the output becomes h(R0^-1 R), within 1 %."""
    rng = np.random.default_rng(7)
    b_in, b_out = 8, 4
    f = s2_polynomial(rng, b_out)
    s2 = S2Conv(1, 2, b_in, b_out).double()
    so3 = SO3Conv(2, 2, b_out, b_out).double()
    beta, alpha = s2_grid(b_in)
    x = s2_points(beta[:, None], alpha[None, :])
    for _ in range(3):
        r0 = rotation_zyz(*rng.uniform(0, 2 * np.pi, 3))
        plain = torch.tensor(f(x))[None, None]
        turned = torch.tensor(f(x @ r0))[None, None]  # f(R0^-1 x): rows x, so x R0 = (R0^T x^T)^T
        h, h_turned = so3(s2(plain)), so3(s2(turned))
        # expected: h at R0^-1 R for every grid rotation R, by synthesis from h's spectrum
        spectrum = so3_analysis(h, b_out)[0].detach().numpy()  # (O, L, M, M)
        rr = np.einsum("ab,jkibc->jkiac", r0.T, so3_grid_rotations(b_out))
        D = wigner_D_at(b_out, *euler_zyz(rr.reshape(-1, 3, 3)))  # (P, L, M, M)
        scale = (2 * np.arange(b_out) + 1) / (8 * np.pi ** 2)
        expected = np.einsum("olmn,plmn,l->op", spectrum, D, scale).real.reshape(h_turned.shape[1:])
        got = h_turned[0].detach().numpy()
        assert np.abs(got - expected).max() < 0.01 * np.abs(expected).max()


def test_gradcheck_in_float64():
    torch.manual_seed(2)
    s2 = S2Conv(1, 2, 4, 2).double()
    so3 = SO3Conv(2, 1, 2, 2).double()
    x = torch.randn(1, 1, 8, 8, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda inp: so3(s2(inp)), (x,))
    weight = so3.weight.detach().clone().requires_grad_(True)
    assert torch.autograd.gradcheck(
        lambda w: torch.func.functional_call(so3, {"weight": w, "bias": so3.bias}, (s2(x.detach()),)), (weight,))


def test_layers_reject_bad_parameters():
    with pytest.raises(ValueError, match="b_out must be at most b_in"):
        S2Conv(1, 1, 4, 8)
    with pytest.raises(ValueError, match="in_channels"):
        SO3Conv(0, 1, 4, 2)
    with pytest.raises(ValueError, match=r"x must be \(batch, 1, 8, 8\)"):
        S2Conv(1, 1, 4, 2)(torch.zeros(1, 1, 6, 6))
