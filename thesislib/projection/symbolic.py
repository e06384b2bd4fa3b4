"""Symbolic checks (sympy) of the claims made in the proofs of Propositions 4.1-4.3.

Each function returns a dict whose boolean entries say whether a claim was proved, plus the
expressions involved, so that the notebook can show both.
"""

from __future__ import annotations

import sympy as sp

D = sp.Symbol("D", positive=True)
eps = sp.Symbol("varepsilon", real=True)


def _proj(v):
    return D * v / v[0]


def _never(inequality, domain) -> bool:
    """True when ``inequality`` (in ``eps``) has no solution in ``domain``."""
    return sp.solve_univariate_inequality(inequality, eps, relational=False, domain=domain) == sp.S.EmptySet


def delta_derivatives() -> dict:
    """Δ(ε) = D / tan ε has Δ' < 0 and Δ'' > 0 on ]0, π/2[ (used by Proposition 4.2)."""
    delta = D / sp.tan(eps)
    d1 = sp.simplify(sp.diff(delta, eps))
    d2 = sp.simplify(sp.diff(delta, eps, 2))
    domain = sp.Interval.open(0, sp.pi / 2)
    # D > 0 factors out of both signs; solve with D = 1.
    return {
        "delta": delta,
        "first_derivative": d1,
        "second_derivative": d2,
        "first_negative": _never(d1.subs(D, 1) >= 0, domain),
        "second_positive": _never(d2.subs(D, 1) <= 0, domain),
    }


def _positive(expr) -> bool:
    """Proves ``expr > 0`` from the symbols' assumptions (after putting it over one denominator);
    an undecided sign counts as not proved."""
    return sp.factor(sp.together(expr)).is_positive is True


def prop43_conditions() -> dict:
    """(4.8)-(4.11) hold for ε1 = (π - θ)/2 and every ε2 in ]0, u2[, for every θ in ]0, π[.

    ``u2 = min(ε1, ε1 + θ - π/2)`` is ``θ/2`` when ``θ <= π/2`` and ``ε1`` when ``θ >= π/2``.
    Each case is parametrised by symbols ``p >= 0, q > 0`` covering it exactly once:
    ``θ = (π/2) / (1 + p)`` (case θ <= π/2) or ``θ = π - (π/2) / (1 + p)`` (case θ >= π/2), and
    ``ε2 = u2 / (1 + q)`` (so ``0 < ε2 < u2``). Every condition then reads "this expression in
    ``p, q`` is positive", which sympy decides from the symbols' signs.
    """
    p = sp.Symbol("p", nonnegative=True)
    q = sp.Symbol("q", positive=True)
    results = {}
    for case, theta in (("theta_le_half_pi", (sp.pi / 2) / (1 + p)), ("theta_ge_half_pi", sp.pi - (sp.pi / 2) / (1 + p))):
        e1 = (sp.pi - theta) / 2
        other = e1 + theta - sp.pi / 2
        u2, rest = (other, e1) if case == "theta_le_half_pi" else (e1, other)
        e2 = u2 / (1 + q)
        conditions = {
            "u2 = min(ε1, ε1 + θ - π/2)": sp.factor(sp.together(rest - u2)).is_nonnegative is True,
            "4.8a (0 < ε2)": e2,
            "4.8b (ε2 < ε1)": e1 - e2,
            "4.9 (ε1 + θ + ε2 < π)": sp.pi - (e1 + theta + e2),
            "4.10 (π/2 < θ + ε1 - ε2)": theta + e1 - e2 - sp.pi / 2,
            "4.11 (ε1 + ε2 < π/2)": sp.pi / 2 - (e1 + e2),
        }
        results[case] = {name: expr if isinstance(expr, bool) else _positive(expr) for name, expr in conditions.items()}
    results["holds"] = all(all(v.values()) for k, v in results.items() if isinstance(v, dict))
    return results


def _vec(names: str):
    return sp.Matrix(sp.symbols(names, real=True))


def _rot_about_i(phi):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(phi), -sp.sin(phi)], [0, sp.sin(phi), sp.cos(phi)]])


def rotation_about_i() -> dict:
    """Rotations about î commute with proj_P, hence preserve d_P identically (4.17)-(4.18)."""
    phi = sp.Symbol("phi", real=True)
    x, y = _vec("x1 x2 x3"), _vec("y1 y2 y3")
    R = _rot_about_i(phi)
    commute = sp.simplify(_proj(R * x) - R * _proj(x))
    dist = lambda a, b: (_proj(a) - _proj(b)).dot(_proj(a) - _proj(b))
    change = sp.simplify(dist(R * x, R * y) - dist(x, y))
    return {"commutes": commute == sp.zeros(3, 1), "distance_preserved": change == 0}


def half_turn_orthogonal_axis() -> dict:
    """A half-turn about an axis ``n ⟂ î`` against the half-turn about ``î``.

    The proof of Proposition 4.1 says both give the same projections. Symbolically they do not:
    ``proj_P(R_n x)`` is the mirror image, across the line of ``P`` through ``D î`` along ``n``, of
    ``proj_P(x)``, while ``proj_P(R_î x)`` is its point reflection through ``D î``; the two differ
    by the reflection with normal ``m = î × n``, an isometry of ``P``. So projected distances are
    preserved (the proposition's conclusion stands), though not for the reason given.
    """
    psi = sp.Symbol("psi", real=True)
    x, y = _vec("x1 x2 x3"), _vec("y1 y2 y3")
    n = sp.Matrix([0, sp.cos(psi), sp.sin(psi)])
    i_hat = sp.Matrix([1, 0, 0])
    m = i_hat.cross(n)
    half_turn = lambda axis: 2 * axis * axis.T - sp.eye(3)
    R_n, R_i = half_turn(n), half_turn(i_hat)
    p_n, p_i = _proj(R_n * x), _proj(R_i * x)
    same = sp.simplify(p_n - p_i) == sp.zeros(3, 1)
    reflect_m = sp.eye(3) - 2 * m * m.T
    up_to_reflection = sp.simplify(p_n - reflect_m * p_i) == sp.zeros(3, 1)
    dist = lambda a, b: (_proj(a) - _proj(b)).dot(_proj(a) - _proj(b))
    preserved = sp.simplify(dist(R_n * x, R_n * y) - dist(x, y)) == 0
    return {"same_projections": same, "difference": sp.simplify(p_n - p_i),
            "same_up_to_reflection": up_to_reflection, "distance_preserved": preserved}


def translation_along_i() -> dict:
    """Translating by ``s î`` scales ``d_P`` by ``h / (h + s)`` for points at a common depth ``h``
    (the "decrease in D" of the proof); for points at different depths it is no single factor."""
    h, s = sp.symbols("h s", positive=True)
    x2, x3, y2, y3 = sp.symbols("x2 x3 y2 y3", real=True)
    x, y = sp.Matrix([h, x2, x3]), sp.Matrix([h, y2, y3])
    t = sp.Matrix([s, 0, 0])
    dist2 = lambda a, b: (_proj(a) - _proj(b)).dot(_proj(a) - _proj(b))
    ratio = sp.simplify(dist2(x + t, y + t) / dist2(x, y))
    expected = (h / (h + s)) ** 2
    return {"squared_ratio": ratio, "factor": h / (h + s), "same_depth_factor_holds": sp.simplify(ratio - expected) == 0}


# --- Combined motions: a witness on the composite (R, t) ---------------------------------------------


def _dist2(a, b):
    """``d_P(a, b)²``."""
    return (_proj(a) - _proj(b)).dot(_proj(a) - _proj(b))


def _rot_about_k(theta):
    return sp.Matrix([[sp.cos(theta), -sp.sin(theta), 0], [sp.sin(theta), sp.cos(theta), 0], [0, 0, 1]])


def translation_ray_witness() -> dict:
    """Every motion ``(R, t)`` with ``t ≠ 0`` changes ``d_P`` of two points on one ray, whatever ``R``.

    ``x = λu`` and ``y = 2λu`` project to one point (``d_P = 0``). With ``a = R u`` normalised to
    ``a · î = 1``, their images ``λa + t, 2λa + t`` have
    ``d_P² = D² λ² ((a × t)_j² + (a × t)_k²) / ((λ + t_i)² (2λ + t_i)²)``, a sum of squares that is
    zero only for ``t = t_i a`` (``t ∥ a``); ``λ = 1 + 2|t_i|`` puts both images in front of the camera.
    Any three of the four candidate directions (``checks.RAY_CANDIDATES``) are independent, so at most
    one is parallel to ``t`` and at most two have ``u = Rᵀa`` on the plane ``u · î = 0``: one is left.
    """
    from .checks import RAY_CANDIDATES

    lam = sp.Symbol("lambda", positive=True)
    a2, a3 = sp.symbols("a2 a3", real=True)
    a, t, u = sp.Matrix([1, a2, a3]), _vec("t1 t2 t3"), _vec("u1 u2 u3")
    cross = a.cross(t)
    formula = D**2 * lam**2 * (cross[1] ** 2 + cross[2] ** 2) / ((lam + t[0]) ** 2 * (2 * lam + t[0]) ** 2)
    after = _dist2(lam * a + t, 2 * lam * a + t)
    zeros = sp.solve([cross[1], cross[2]], [t[1], t[2]], dict=True)
    w = sp.Symbol("w", nonnegative=True)  # |t_i|, both signs of t_i
    depth = [e.subs(lam, 1 + 2 * w).subs(t[0], sign * w) for e in (lam + t[0], 2 * lam + t[0]) for sign in (1, -1)]
    triples = [sp.Matrix(RAY_CANDIDATES[list(k)].tolist()).det() for k in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))]
    result = {
        "before_is_zero": sp.simplify(_dist2(lam * u, 2 * lam * u)) == 0,
        "after": formula,
        "after_formula_holds": sp.simplify(after - formula) == 0,
        "zero_only_if_parallel": len(zeros) == 1 and sp.simplify(t.subs(zeros[0]) - t[0] * a) == sp.zeros(3, 1),
        "images_in_front": all(_positive(e) for e in depth),
        "candidates_in_general_position": all(d != 0 for d in triples),
    }
    result["holds"] = all(v for k, v in result.items() if k != "after")
    return result


def tilt_reduction() -> dict:
    """For ``t = 0``, ``R = R_r R_i`` (a turn ``R_r`` by ``θ`` about ``n ⟂ î``, then nothing but a turn
    ``R_i`` about ``î``): the composite maps ``R_iᵀ b, R_iᵀ c`` to ``R_r b, R_r c``, and ``R_iᵀ`` keeps
    ``d_P``. So the composite changes the pair ``(R_iᵀ b, R_iᵀ c)`` exactly as ``R_r`` changes ``(b, c)``,
    which Proposition 4.3 makes non-zero for ``0 < θ < π``: no turn about ``î`` can cancel a tilt."""
    theta, psi, phi = sp.symbols("theta psi phi", real=True)
    n = sp.Matrix([0, sp.cos(psi), sp.sin(psi)])
    cross_n = sp.Matrix([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    R_r = sp.cos(theta) * sp.eye(3) + sp.sin(theta) * cross_n + (1 - sp.cos(theta)) * n * n.T
    R_i = _rot_about_i(phi)
    x, y = _vec("x1 x2 x3"), _vec("y1 y2 y3")
    maps = sp.simplify(R_r * R_i * R_i.T - R_r) == sp.zeros(3, 3)
    keeps = sp.simplify(_dist2(R_i.T * x, R_i.T * y) - _dist2(x, y)) == 0
    return {"maps_to_c2_images": maps, "inverse_c1_keeps_distance": keeps, "holds": maps and keeps}


def allowed_composites() -> dict:
    """Every rotation with ``R î = ±î`` keeps ``d_P``. Such a rotation is ``diag(1, Q)`` with ``Q`` a
    plane rotation (a turn about ``î``), or ``diag(-1, Q)`` with ``Q`` a plane reflection (a half-turn
    about an axis orthogonal to ``î`` after any turn about ``î``): its first column is ``±î``, so its
    first row is too."""
    psi = sp.Symbol("psi", real=True)
    c, s = sp.cos(psi), sp.sin(psi)
    x, y = _vec("x1 x2 x3"), _vec("y1 y2 y3")
    forms = {"R î = î": sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]]),
             "R î = -î": sp.Matrix([[-1, 0, 0], [0, c, s], [0, s, -c]])}
    result = {}
    for name, R in forms.items():
        rotation = sp.simplify(R * R.T) == sp.eye(3) and sp.simplify(R.det()) == 1
        result[name] = rotation and sp.simplify(_dist2(R * x, R * y) - _dist2(x, y)) == 0
    result["holds"] = all(result.values())
    return result


def axis_points_in_combined_motions() -> dict:
    """Where the proof's step for ``c4`` fails: it uses two points ``k1 î, k2 î`` of the optical axis,
    which ``c3 · c2 · c1`` would leave with ``d_P = 0``.

    Under ``c3 · c2`` (a turn by ``θ`` about ``k̂``, then ``s î``) their ``d_P`` becomes
    ``D |s sin θ (k1 - k2)| / |(k1 cos θ + s)(k2 cos θ + s)|``: not zero once both factors are
    non-trivial. And the motion ``(R, s R î)`` (translate along the axis, then turn), whose factors
    c4, c3, c2 are all non-trivial for ``0 < θ < π/2, s ≠ 0``, keeps ``d_P`` of every such pair at 0,
    so these witnesses cannot see it. (The axis ``k̂`` stands for any axis orthogonal to ``î``: a turn
    about ``î`` maps one to another and keeps ``d_P``.)
    """
    theta, s = sp.symbols("theta s", real=True)
    k1, k2 = sp.symbols("k1 k2", positive=True)
    i_hat = sp.Matrix([1, 0, 0])
    R = _rot_about_k(theta)
    c3_c2 = sp.factor(sp.simplify(_dist2(R * (k1 * i_hat) + s * i_hat, R * (k2 * i_hat) + s * i_hat)))
    expected = D**2 * s**2 * sp.sin(theta) ** 2 * (k1 - k2) ** 2 / (
        (k1 * sp.cos(theta) + s) ** 2 * (k2 * sp.cos(theta) + s) ** 2)
    t = s * (R * i_hat)
    blind = sp.simplify(_dist2(R * (k1 * i_hat) + t, R * (k2 * i_hat) + t)) == 0
    factors = {"c4": sp.simplify(t - t[0] * i_hat), "c3": sp.simplify(t[0] * i_hat)}
    return {"c3_c2_distance_squared": c3_c2, "c3_c2_moves_axis_points": sp.simplify(c3_c2 - expected) == 0,
            "translate_then_turn_keeps_axis_pairs": blind, "translate_then_turn_factors": factors,
            "holds": sp.simplify(c3_c2 - expected) == 0 and blind}


def combined_motions() -> dict:
    """The direct argument on the composite, in three parts: a translation is caught by a pair on one
    ray (:func:`translation_ray_witness`), a tilt without translation by the Prop. 4.3 pair turned back
    by ``c1`` (:func:`tilt_reduction`), and the allowed rotations keep ``d_P``
    (:func:`allowed_composites`); plus where the factor-by-factor proof falls short
    (:func:`axis_points_in_combined_motions`)."""
    parts = {"translation": translation_ray_witness(), "tilt": tilt_reduction(),
             "allowed": allowed_composites(), "proof_gap": axis_points_in_combined_motions()}
    return {**parts, "holds": all(p["holds"] for p in parts.values())}
