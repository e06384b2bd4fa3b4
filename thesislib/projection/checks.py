"""Numeric checks of Propositions 4.1-4.3 on random transforms and points.

Each ``check_*`` function returns a dict with ``holds`` (every check passed), ``cases`` (how many
transforms or configurations were tried) and ``largest_violation`` (the worst deviation from the
claim that was seen), plus details. Random draws make these checks evidence, not proofs: a
property that holds for thousands of random cases could still fail on a set of measure zero; the
witnesses of non-invariance, in contrast, are the deterministic constructions of the proofs.
"""

from __future__ import annotations

import numpy as np

from . import (I_HAT, angular_distance, compose, prop43_counterexample, preserves_projected_distances,
               projected_distance, rotation_matrix)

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


def relative_change(motion, x, y, D: float = 1.0) -> np.ndarray:
    """``|d_P(g x, g y) - d_P(x, y)| / d_P(x, y)`` for pairs of points."""
    R, t = motion
    before = projected_distance(x, y, D)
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
