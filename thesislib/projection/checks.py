"""Numeric checks of Propositions 4.1-4.3 on random transforms and points.

Each ``check_*`` function returns a dict with ``holds`` (every check passed), ``cases`` (how many
transforms or configurations were tried) and ``largest_violation`` (the worst deviation from the
claim that was seen), plus details. Random draws make these checks evidence, not proofs: a
property that holds for thousands of random cases could still fail on a set of measure zero; the
witnesses of non-invariance, in contrast, are the deterministic constructions of the proofs.
"""

from __future__ import annotations

import numpy as np

from ..arguments import integer, number
from . import (I_HAT, check_rigid, angular_distance, apply, compose, decompose, prop43_counterexample,
               preserves_projected_distances, projected_distance, rotation_matrix, rotation_vector)

RTOL = 1e-9  # relative change of d_P regarded as "no change" (float64 round-off is about 1e-15)


def _unit_orthogonal_to_i(rng):
    psi = rng.uniform(0, 2 * np.pi)
    return np.array([0.0, np.cos(psi), np.sin(psi)])


def random_motion(rng, kind: str):
    """A random rigid motion ``(R, t)`` of one kind of the decomposition (4.15), or a product."""
    I3, zero = np.eye(3), np.zeros(3)
    if kind == "c1":  # rotation about î
        return rotation_matrix(rng.uniform(-np.pi, np.pi) * I_HAT), zero
    if kind == "c2":  # rotation about an axis orthogonal to î, angle in ]0, π[
        return rotation_matrix(rng.uniform(1e-3, np.pi - 1e-3) * _unit_orthogonal_to_i(rng)), zero
    if kind == "c2_half_turn":  # angle exactly π
        return rotation_matrix(np.pi * _unit_orthogonal_to_i(rng)), zero
    if kind == "c3":  # translation along ±î
        return I3, rng.choice([-1, 1]) * rng.uniform(0.05, 2.0) * I_HAT
    if kind == "c4":  # translation orthogonal to î
        return I3, rng.uniform(0.05, 2.0) * _unit_orthogonal_to_i(rng)
    if kind == "c1_c2_half_turn":  # the other component of the invariant set
        return compose(random_motion(rng, "c2_half_turn"), random_motion(rng, "c1"))
    if kind == "general":  # a random element of SE(3)
        q = rng.normal(size=4)
        from scipy.spatial.transform import Rotation

        return Rotation.from_quat(q / np.linalg.norm(q)).as_matrix(), rng.normal(size=3)
    raise ValueError(f"kind must be one of {', '.join(MOTION_KINDS)}; got {kind!r}")


MOTION_KINDS = ("c1", "c2", "c2_half_turn", "c3", "c4", "c1_c2_half_turn", "general")
INVARIANT_KINDS = ("c1", "c2_half_turn", "c1_c2_half_turn")


def random_points(rng, n: int) -> np.ndarray:
    """Points in front of the camera (``x · î`` in [0.5, 5]) within a 120-degree cone."""
    depth = rng.uniform(0.5, 5.0, size=n)
    lateral = rng.uniform(-1.5, 1.5, size=(n, 2)) * depth[:, None]
    return np.column_stack([depth, lateral])


def relative_change(motion, x, y, D: float = 1.0, before: np.ndarray | None = None) -> np.ndarray:
    """``|d_P(g x, g y) - d_P(x, y)| / d_P(x, y)`` for pairs of points (``before``: their
    ``d_P(x, y)`` when already known, as in a search that moves the same pairs many times)."""
    R, t = motion
    before = projected_distance(x, y, D) if before is None else before
    after = projected_distance(x @ R.T + t, y @ R.T + t, D)
    return np.abs(after - before) / before


def witness(kind: str, motion) -> float:
    """The relative change of d_P on the deterministic witness pair of the proof for this kind:
    the Prop. 4.3 triplet for ``c2``, two points at one depth for ``c3``, two points on the
    optical axis for ``c4`` (0 there, so the absolute change is returned)."""
    R, t = motion
    if kind == "c2":
        from . import rotation_vector

        a, b, c = prop43_counterexample(rotation_vector(R))
        return float(relative_change(motion, b[None], c[None])[0])
    if kind == "c3":
        x, y = np.array([[1.0, 0.2, 0.1]]), np.array([[1.0, -0.3, 0.4]])
        return float(relative_change(motion, x, y)[0])
    if kind == "c4":
        x, y = np.array([1.0, 0, 0]), np.array([2.0, 0, 0])
        return float(projected_distance(x + t, y + t))
    raise ValueError(f"no witness for kind {kind!r}")


def check_prop41(rng, n_transforms: int = 1000, n_pairs: int = 200, progress: bool = True) -> dict:
    """Proposition 4.1 on random transforms of every kind.

    For the kinds the proposition calls invariant, the largest relative change of d_P over random
    pairs must stay at round-off; for the others, the proof's witness pair must change; and
    :func:`preserves_projected_distances` must classify every transform as the measurements do.
    """
    from tqdm import tqdm

    per_kind, holds, worst = {}, True, 0.0
    for kind in tqdm(MOTION_KINDS, desc="Proposition 4.1, kinds of motion",
                     disable=None if progress else True):
        changes, witnesses, agree = [], [], 0
        for _ in range(n_transforms):
            motion = random_motion(rng, kind)
            x, y = random_points(rng, n_pairs), random_points(rng, n_pairs)
            change = float(np.max(relative_change(motion, x, y)))
            changes.append(change)
            invariant = kind in INVARIANT_KINDS
            if kind in ("c2", "c3", "c4"):
                witnesses.append(witness(kind, motion))
            measured_invariant = change <= RTOL and (not witnesses or witnesses[-1] <= RTOL)
            agree += preserves_projected_distances(*motion) == measured_invariant == invariant
        invariant = kind in INVARIANT_KINDS
        ok = agree == n_transforms
        if invariant:
            ok &= max(changes) <= RTOL
            worst = max(worst, max(changes))
        elif witnesses:
            ok &= min(witnesses) > RTOL
        else:
            ok &= min(changes) > RTOL
        per_kind[kind] = {"invariant": invariant, "largest_relative_change": max(changes),
                          "smallest_largest_change": min(changes),
                          "smallest_witness_change": min(witnesses) if witnesses else None,
                          "classified_correctly": agree, "holds": bool(ok)}
        holds &= ok
    return {"holds": bool(holds), "cases": n_transforms * len(MOTION_KINDS), "largest_violation": worst,
            "pairs_per_transform": n_pairs, "kinds": per_kind}


def check_prop42(rng, n: int = 5000) -> dict:
    """Proposition 4.2 on random rotations (4.1) and point pairs (4.2) meeting its premise."""
    cases, worst, margins = 0, -np.inf, []
    while cases < n:
        theta = rng.uniform(1e-3, np.pi - 1e-3)
        axis = _unit_orthogonal_to_i(rng)
        m = np.cross(I_HAT, axis)
        radius = rng.uniform(0.1, 10.0)
        e_b, e_c = rng.uniform(1e-3, np.pi / 2 - 1e-3, size=2)
        b = radius * (np.cos(e_b) * m + np.sin(e_b) * I_HAT)
        c = radius * (np.cos(e_c) * m + np.sin(e_c) * I_HAT)
        R = rotation_matrix(theta * axis)
        if (R @ b) @ m <= 0 or (R @ c) @ m <= 0:
            continue  # premise of the implication not met
        cases += 1
        before, after = projected_distance(b, c), projected_distance(R @ b, R @ c)
        worst = max(worst, (after - before) / before)
        margins.append((before - after) / before)
    return {"holds": bool(worst < 0), "cases": cases, "largest_violation": max(0.0, float(worst)),
            "smallest_relative_decrease": float(min(margins)), "median_relative_decrease": float(np.median(margins))}


def _random_triplet(rng):
    """A random rotation meeting (4.1), the proof's triplet for it, its axis and the radius."""
    theta = rng.uniform(1e-3, np.pi - 1e-3)
    axis = _unit_orthogonal_to_i(rng)
    radius = rng.uniform(0.1, 10.0)
    a, b, c = prop43_counterexample(theta * axis, radius=radius)
    return rotation_matrix(theta * axis), axis, radius, a, b, c


def check_prop43(rng, n: int = 5000) -> dict:
    """The proof's triplet satisfies (4.7) for random rotations meeting (4.1)."""
    worst_equality, smallest_gap, on_circle = 0.0, np.inf, True
    for _ in range(n):
        R, axis, radius, a, b, c = _random_triplet(rng)
        ab, bc = projected_distance(a, b), projected_distance(b, c)
        Rab, Rbc = projected_distance(R @ a, R @ b), projected_distance(R @ b, R @ c)
        worst_equality = max(worst_equality, abs(ab - Rbc) / ab, abs(bc - Rab) / bc)
        smallest_gap = min(smallest_gap, (ab - bc) / ab)
        for p in (a, b, c):
            on_circle &= abs(np.linalg.norm(p) - radius) < 1e-9 * radius and abs(p @ axis) < 1e-9 * radius
    holds = worst_equality <= RTOL and smallest_gap > 0 and on_circle
    return {"holds": bool(holds), "cases": n, "largest_violation": float(worst_equality),
            "smallest_relative_gap": float(smallest_gap), "points_on_circle": bool(on_circle)}


def check_translation_in_proof(rng, n: int = 5000) -> dict:
    """The proof's use of ``c3``: a forward translation shrinks the projected distances of the
    Prop. 4.3 points and of their images under ``c2`` (a backward one, its inverse, stretches them)."""
    worst = 0.0
    for _ in range(n):
        R, _, radius, a, b, c = _random_triplet(rng)
        s = rng.uniform(0.0, 5.0) * radius
        for x, y in ((a, b), (b, c), (R @ a, R @ b), (R @ b, R @ c)):
            before = projected_distance(x, y)
            forward = projected_distance(x + s * I_HAT, y + s * I_HAT)
            worst = max(worst, (forward - before) / before)
    return {"holds": bool(worst <= RTOL), "cases": n, "largest_violation": float(max(worst, 0.0))}


def check_spherical(rng, n_transforms: int = 1000, n_pairs: int = 200) -> dict:
    """Angular distance is invariant under every rotation, and not under translations."""
    rot_change, trans_change = 0.0, []
    for _ in range(n_transforms):
        R, _ = random_motion(rng, "general")
        x, y = random_points(rng, n_pairs), random_points(rng, n_pairs)
        before = angular_distance(x, y)
        rot_change = max(rot_change, float(np.max(np.abs(angular_distance(x @ R.T, y @ R.T) - before))))
        t = rng.normal(size=3)
        trans_change.append(float(np.max(np.abs(angular_distance(x + t, y + t) - before))))
    return {"holds": bool(rot_change <= 1e-12 and min(trans_change) > 1e-6), "cases": 2 * n_transforms,
            "largest_violation": rot_change, "rotation_largest_change_rad": rot_change,
            "translation_smallest_largest_change_rad": min(trans_change),
            "translation_median_largest_change_rad": float(np.median(trans_change))}


# --- Combined motions: the composite (R, t) as a whole, not factor by factor ------------------------
#
# The proof of Proposition 4.1 argues each factor of (4.15) on its own. "Each forbidden factor changes
# some d_P" does not give "their product changes some d_P": the forbidden motions are not closed
# under products (A·F⁻¹ and F are forbidden when F is and A is allowed; their product A is allowed).
# The functions below build a witness on the composite motion itself and try to break it.

RAY_CANDIDATES = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 1.0], [1.0, -1.0, -1.0]])
"""Directions ``a`` (``a · î = 1``) of the images of the translation witness; any three of them are
linearly independent, so at most one is parallel to a given ``t`` and at most two lie in any plane."""

K_HAT = np.array([0.0, 0.0, 1.0])


def _ray_witness(R, t):
    """Two points on one ray through the camera (so ``d_P = 0``) whose images are not on one ray.

    ``x = λu, y = 2λu`` with ``u = Rᵀa`` go to ``λa + t, 2λa + t``, which lie on one ray only if
    ``t ∥ a``; ``a`` is the candidate of :data:`RAY_CANDIDATES` furthest from ``t``'s direction (with
    ``u`` off the plane ``x · î = 0``), preferring ``u`` in front of the camera; ``λ = 1 + 2|t · î|``
    puts both images in front of the camera.
    """
    sines = np.linalg.norm(np.cross(RAY_CANDIDATES, t), axis=1) / (
        np.linalg.norm(RAY_CANDIDATES, axis=1) * np.linalg.norm(t))
    u = RAY_CANDIDATES @ R  # row k is (Rᵀ a_k)ᵀ
    depth = u[:, 0] / np.linalg.norm(u, axis=1)
    score = sines * np.abs(depth)
    good = np.flatnonzero(score >= 0.1 * score.max())
    k = max(good, key=lambda j: (depth[j] > 0, score[j]))
    lam = 1.0 + 2.0 * abs(t[0])
    return lam * u[k], 2.0 * lam * u[k]


def _tilt_witness(R):
    """For ``t = 0`` and ``R î ≠ ±î``: write ``R = R_r R_i`` (factors c2, c1 of :func:`decompose`).
    The motion maps ``R_iᵀ p, R_iᵀ q`` to ``R_r p, R_r q`` and ``R_iᵀ`` keeps ``d_P``, so a pair that
    ``R_r`` changes gives one that ``R`` changes: the pair ``(b, c)`` of the Prop. 4.3 triplet, or,
    for a tilt below π/4, a pair meeting Prop. 4.2's premise (first order in the tilt, where the
    triplet's change is second order); the one changed more."""
    _, _, (R_r, _), (R_i, _) = decompose(R, np.zeros(3))
    n = rotation_vector(R_r)
    theta = float(np.linalg.norm(n))
    _, b, c = prop43_counterexample(n)
    pairs = [(b, c)]
    if theta < np.pi / 4:
        m = np.cross(I_HAT, n / theta)
        point = lambda e: np.cos(e) * m + np.sin(e) * I_HAT
        room = np.pi / 2 - theta  # both points and their images stay on the side of m
        pairs.append((point(room / 3), point(2 * room / 3)))
    changes = [float(relative_change((R_r, np.zeros(3)), p[None], q[None])[0]) for p, q in pairs]
    p, q = pairs[int(np.argmax(changes))]
    return R_i.T @ p, R_i.T @ q


def composite_witness(motion, D: float = 1.0, atol: float = 1e-9):
    """A pair of points whose projected distance the whole motion ``(R, t)`` changes, or ``None``
    when :func:`preserves_projected_distances` calls it invariant (with the same ``atol``).

    ``t ≠ 0``: two points on one ray (:func:`_ray_witness`), whatever the rotation; ``t = 0``: the
    tilt witness (:func:`_tilt_witness`). The witness uses the composite, so no cancellation between
    factors can hide it. Returns ``kind`` ("translation" or "tilt"), the points ``x, y``, ``d_P``
    before and after, and ``change``: relative for a tilt, ``after / D`` for a translation (before is 0).
    """
    D = number("D", D, low=0, open_low=True)
    atol = number("atol", atol, low=0)
    R, t = check_rigid(*motion)
    if preserves_projected_distances(R, t, atol):
        return None
    kind = "translation" if np.linalg.norm(t) > atol else "tilt"
    x, y = _ray_witness(R, t) if kind == "translation" else _tilt_witness(R)
    before = float(projected_distance(x, y, D))
    after = float(projected_distance(apply((R, t), x), apply((R, t), y), D))
    change = abs(after - before) / (before if kind == "tilt" else D)
    return {"kind": kind, "x": x, "y": y, "before": before, "after": after, "change": float(change)}


def proof_witness_change(motion) -> float:
    """The largest change that the proof's own witnesses see on the whole motion: both gaps of the
    Prop. 4.3 triplet (unit radius) of its factor ``c2`` (relative change), and ``d_P`` of the images
    of two points on the optical axis, ``î`` and ``2î`` (0 before)."""
    R, t = check_rigid(*motion)
    changes = [float(projected_distance(apply((R, t), I_HAT), apply((R, t), 2 * I_HAT)))]
    n = rotation_vector(decompose(R, t)[2][0])
    if 1e-9 < np.linalg.norm(n) < np.pi - 1e-9:
        a, b, c = prop43_counterexample(n)
        changes += [float(v) for v in relative_change((R, t), np.array([a, b]), np.array([b, c]))]
    return max(changes)


def _translate_then_tilt(theta, s):
    """``x -> R(x + s î)`` with ``R`` the turn by ``theta`` about ``k̂``: the motion ``(R, s R î)``."""
    R = rotation_matrix(theta * K_HAT)
    return R, s * (R @ I_HAT)


def proof_blind_spot(start=(2.0, 1.0)) -> dict:
    """A combined motion on which every witness of the proof sees nothing.

    ``(R, s R î)`` (translate along the axis, then turn about ``k̂``) keeps every pair of points of the
    optical axis on one ray, so the axis witnesses see nothing for any ``θ, s``; ``θ`` and ``s`` are then
    solved (from ``start``) so that both gaps of the unit Prop. 4.3 triplet of its ``c2`` keep their
    ``d_P``. Returns the motion, ``θ``, ``s``, the sizes of its factors c4, c3, c2, what the proof's
    witnesses see and what :func:`composite_witness` sees.
    """
    from scipy.optimize import least_squares

    def gaps(p):
        motion = _translate_then_tilt(*p)
        a, b, c = prop43_counterexample(p[0] * K_HAT)
        pts, images = np.array([a, b, c]), apply(motion, np.array([a, b, c]))
        return projected_distance(images[:2], images[1:]) / projected_distance(pts[:2], pts[1:]) - 1.0

    sol = least_squares(gaps, np.asarray(start, float), bounds=([1e-3, -10.0], [np.pi - 1e-3, 10.0]),
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    motion = _translate_then_tilt(*sol.x)
    c4, c3, c2, _ = decompose(*motion)
    return {"motion": motion, "rotation_angle": float(sol.x[0]), "translation": float(sol.x[1]),
            "factor_sizes": {"c4": float(np.linalg.norm(c4[1])), "c3": float(np.linalg.norm(c3[1])),
                             "c2": float(np.linalg.norm(rotation_vector(c2[0])))},
            "proof_witness_change": proof_witness_change(motion),
            "composite_witness_change": composite_witness(motion)["change"]}


def _random_allowed(rng):
    return random_motion(rng, str(rng.choice(INVARIANT_KINDS)))


def _inverse(motion):
    R, t = motion
    return R.T, -R.T @ t


def _small_forbidden(rng, size):
    """A forbidden motion of size ``size``: a tilt, a translation along or across ``î``, or both."""
    kind = rng.choice(["tilt", "along", "across", "both"])
    R = rotation_matrix(size * _unit_orthogonal_to_i(rng)) if kind in ("tilt", "both") else np.eye(3)
    if kind == "along":
        return R, size * rng.choice([-1.0, 1.0]) * I_HAT
    if kind in ("across", "both"):
        return R, size * (_unit_orthogonal_to_i(rng) if kind == "across" else rng.normal(size=3) / np.sqrt(3))
    return R, np.zeros(3)


def combined_motion(rng, kind: str):
    """A random combined motion of one kind of :data:`COMBINED_KINDS` (all outside the allowed set).

    ``all_factors``: c4·c3·c2·c1, each factor non-trivial; ``general``: a random element of SE(3);
    ``rotation``: a random rotation (c2·c1, any tilt, no translation);
    ``pivot``: a turn about an axis orthogonal to ``î`` through a point ``h î`` of the optical axis
    (the point stays put), then c1; ``translate_then_tilt``: ``(R, s R î)·c1``, which keeps points of
    the optical axis on one ray; ``small_on_allowed``: an allowed motion with a small forbidden part
    (size 10⁻⁴ to 10⁻²) on either side.
    """
    if kind == "all_factors":
        return compose(*(random_motion(rng, k) for k in ("c4", "c3", "c2", "c1")))
    if kind == "general":
        return random_motion(rng, "general")
    if kind == "rotation":
        return random_motion(rng, "general")[0], np.zeros(3)
    if kind == "pivot":
        R = rotation_matrix(rng.uniform(1e-3, np.pi - 1e-3) * _unit_orthogonal_to_i(rng))
        return compose((R, (np.eye(3) - R) @ (rng.uniform(0.5, 5.0) * I_HAT)), random_motion(rng, "c1"))
    if kind == "translate_then_tilt":
        R = rotation_matrix(rng.uniform(1e-3, np.pi - 1e-3) * _unit_orthogonal_to_i(rng))
        s = rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 2.0)
        return compose((R, s * (R @ I_HAT)), random_motion(rng, "c1"))
    if kind == "small_on_allowed":
        allowed, small = _random_allowed(rng), _small_forbidden(rng, 10 ** rng.uniform(-4, -2))
        return compose(allowed, small) if rng.random() < 0.5 else compose(small, allowed)
    raise ValueError(f"kind must be one of {', '.join(COMBINED_KINDS)}; got {kind!r}")


COMBINED_KINDS = ("all_factors", "general", "rotation", "pivot", "translate_then_tilt", "small_on_allowed")


def allowed_product(rng):
    """Two forbidden factors whose product is allowed: ``(A·F⁻¹, F)`` with ``A`` allowed and ``F`` a
    random combined motion; returns the two factors."""
    allowed, forbidden = _random_allowed(rng), combined_motion(rng, str(rng.choice(COMBINED_KINDS)))
    return compose(allowed, _inverse(forbidden)), forbidden


_HALF_TURN_J = rotation_matrix([0.0, np.pi, 0.0])


def _search_motion(p, size, flip):
    """The motion of search parameters ``p`` (6 numbers): its forbidden part ``(t, tilt vector)``
    has length ``size`` along the direction ``p[:5]``; ``p[5]`` turns about ``î``; ``flip`` puts a
    half-turn about ``ĵ`` in, near the other component of the allowed set."""
    v = size * p[:5] / max(float(np.linalg.norm(p[:5])), 1e-300)
    R = rotation_matrix([0.0, v[3], v[4]])
    if flip:
        R = R @ _HALF_TURN_J
    return R @ rotation_matrix(p[5] * I_HAT), v[:3]


def search_smallest_change(rng, x, y, size: float, flip: bool, n_starts: int) -> float:
    """The smallest largest relative change of ``d_P`` over the pairs ``(x, y)`` that Nelder-Mead
    finds among motions whose forbidden part has length ``size`` (translation in the points' units,
    tilt in radians), from ``n_starts`` random starts."""
    from scipy.optimize import minimize

    size = number("size", size, low=0, open_low=True)
    n_starts = integer("n_starts", n_starts, low=1)
    before = projected_distance(x, y)
    worst = lambda p: float(np.max(relative_change(_search_motion(p, size, flip), x, y, before=before)))
    best = np.inf
    for _ in range(n_starts):
        result = minimize(worst, rng.normal(size=6), method="Nelder-Mead",
                          options={"maxiter": 1000, "xatol": 1e-10, "fatol": 1e-15})
        best = min(best, float(result.fun))
    return best


SEARCH_SIZES = (1e-4, 1e-2, 0.3)


def check_combined(rng, n_transforms: int = 1000, n_pairs: int = 200, n_starts: int | None = None,
                   progress: bool = True) -> dict:
    """Proposition 4.1 on combined motions, judged on the composite.

    For every kind of :data:`COMBINED_KINDS` (``n_transforms`` motions each) and the proof's blind
    spot: the classifier must call the motion forbidden, :func:`composite_witness` must find a pair
    it changes, and the largest relative change over ``n_pairs`` random pairs must exceed round-off.
    Products of two forbidden factors that are allowed (:func:`allowed_product`) must keep every
    pair and be classified allowed, each factor forbidden. A Nelder-Mead search (``n_starts`` starts,
    default ``n_transforms // 200`` within [2, 50]) minimises the largest relative change over a fixed
    point set among motions with a forbidden part of each length of :data:`SEARCH_SIZES`, near both
    components of the allowed set; every minimum must stay above round-off.
    """
    from tqdm import tqdm

    n_transforms = integer("n_transforms", n_transforms, low=1)
    n_pairs = integer("n_pairs", n_pairs, low=1)
    n_starts = integer("n_starts", max(2, min(50, n_transforms // 200)) if n_starts is None else n_starts, low=1)
    kinds, smallest, blind = {}, np.inf, proof_blind_spot()
    for kind in tqdm(COMBINED_KINDS + ("proof_blind_spot",), desc="Proposition 4.1, combined motions",
                     disable=None if progress else True):
        count = 1 if kind == "proof_blind_spot" else n_transforms
        flagged, witness_changes, changes = 0, {"translation": [], "tilt": []}, []
        for _ in range(count):
            motion = blind["motion"] if kind == "proof_blind_spot" else combined_motion(rng, kind)
            found = composite_witness(motion)
            x, y = random_points(rng, n_pairs), random_points(rng, n_pairs)
            changes.append(float(np.max(relative_change(motion, x, y))))
            if found is not None:
                witness_changes[found["kind"]].append(found["change"])
            flagged += (not preserves_projected_distances(*motion) and found is not None
                        and found["change"] > RTOL and changes[-1] > RTOL)
        smallest = min(smallest, min(changes))
        kinds[kind] = {"cases": count, "flagged": flagged, "holds": flagged == count,
                       "smallest_largest_change": min(changes),
                       "smallest_witness_change": {k: min(v) if v else None for k, v in witness_changes.items()}}
    allowed_changes, allowed_ok = [], 0
    for _ in range(n_transforms):
        first, second = allowed_product(rng)
        product = compose(first, second)
        x, y = random_points(rng, n_pairs), random_points(rng, n_pairs)
        allowed_changes.append(float(np.max(relative_change(product, x, y))))
        allowed_ok += (preserves_projected_distances(*product) and composite_witness(product) is None
                       and composite_witness(first) is not None and composite_witness(second) is not None
                       and allowed_changes[-1] <= RTOL)
    x, y = random_points(rng, n_pairs), random_points(rng, n_pairs)
    search = {f"{size:g}": min(search_smallest_change(rng, x, y, size, flip, n_starts) for flip in (False, True))
              for size in SEARCH_SIZES}
    smallest_ratio = min(v / float(k) for k, v in search.items())
    holds = all(k["holds"] for k in kinds.values()) and allowed_ok == n_transforms and min(search.values()) > RTOL
    return {"holds": bool(holds), "cases": sum(k["cases"] for k in kinds.values()) + n_transforms
            + 2 * len(SEARCH_SIZES) * n_starts,
            "largest_violation": max(allowed_changes), "pairs_per_transform": n_pairs,
            "smallest_largest_change": min(smallest, min(search.values())), "kinds": kinds,
            "allowed_products": {"cases": n_transforms, "classified_correctly": allowed_ok,
                                 "largest_relative_change": max(allowed_changes), "holds": allowed_ok == n_transforms},
            "search": {"starts": n_starts, "smallest_largest_change_by_size": search,
                       "smallest_change_per_unit_size": smallest_ratio, "holds": bool(min(search.values()) > RTOL)},
            "proof_blind_spot": {**{k: v for k, v in blind.items() if k != "motion"},
                                 "proof_witnesses_blind": blind["proof_witness_change"] <= RTOL}}
