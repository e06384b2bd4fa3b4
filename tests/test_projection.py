"""Propositions 4.1-4.3: the projection functions, the decomposition, the counterexample."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from thesislib.camera import WideAngleCamera, box_corners
from thesislib.projection import (I_HAT, angular_distance, apply, compose, decompose, prop43_counterexample,
                                  preserves_projected_distances, proj_plane, projected_distance, rotation_matrix,
                                  rotation_vector)
from thesislib.projection import checks, symbolic
from thesislib.projection.distortion import rotation_sweep

finite = st.floats(-3, 3, allow_nan=False)
quaternions = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 1e-3)
vectors = st.tuples(finite, finite, finite).map(np.array)


def rot_from_quat(q):
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(q) / np.linalg.norm(q)).as_matrix()


def test_projection_known_values():
    assert np.allclose(proj_plane([2.0, 2.0, 4.0], D=1.0), [1.0, 1.0, 2.0])
    assert projected_distance([1, 0, 0], [1, 1, 0]) == pytest.approx(1.0)
    assert projected_distance([2, 2, 0], [1, 1, 0]) == pytest.approx(0.0)  # same ray
    assert projected_distance([1, 0, 0], [1, 1, 0], D=3.0) == pytest.approx(3.0)
    x = np.random.default_rng(0).normal(size=(4, 5, 3)) + [3, 0, 0]
    assert projected_distance(x, x[::-1]).shape == (4, 5)


def test_angular_distance_known_values():
    assert angular_distance([1, 0, 0], [0, 2, 0]) == pytest.approx(np.pi / 2)
    assert angular_distance([1, 0, 0], [-3, 0, 0]) == pytest.approx(np.pi)
    assert angular_distance([1, 1, 0], [5, 5, 0]) == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(100, 3)), rng.normal(size=(100, 3))
    cos = np.sum(x * y, 1) / np.linalg.norm(x, axis=1) / np.linalg.norm(y, axis=1)
    assert np.allclose(angular_distance(x, y), np.arccos(cos))


@settings(max_examples=200, deadline=None)
@given(quaternions, vectors)
def test_decomposition_round_trip_and_classes(q, t):
    R = rot_from_quat(q)
    c4, c3, c2, c1 = decompose(R, t)
    R2, t2 = compose(c4, c3, c2, c1)
    assert np.allclose(R2, R, atol=1e-10) and np.allclose(t2, t, atol=1e-10)
    assert np.allclose(c1[0] @ I_HAT, I_HAT, atol=1e-9) and np.allclose(c1[1], 0)  # rotation about î
    assert abs(rotation_vector(c2[0]) @ I_HAT) < 1e-9 and np.allclose(c2[1], 0)  # axis orthogonal to î
    assert np.allclose(c3[0], np.eye(3)) and np.allclose(np.cross(c3[1], I_HAT), 0)  # along î
    assert np.allclose(c4[0], np.eye(3)) and abs(c4[1] @ I_HAT) < 1e-12  # orthogonal to î


def test_decomposition_of_a_reversing_rotation():
    R = rotation_matrix(np.pi * np.array([0, 0.6, 0.8])) @ rotation_matrix([0.7, 0, 0])
    c4, c3, c2, c1 = decompose(R, np.zeros(3))
    assert np.allclose(compose(c4, c3, c2, c1)[0], R)
    assert np.allclose(c1[0] @ I_HAT, I_HAT)
    assert np.linalg.norm(rotation_vector(c2[0])) == pytest.approx(np.pi)


def test_characterisation_of_prop_41():
    rng = np.random.default_rng(2)
    assert preserves_projected_distances(rotation_matrix([1.3, 0, 0]), np.zeros(3))
    assert preserves_projected_distances(rotation_matrix(np.pi * np.array([0, 0.6, 0.8])), np.zeros(3))
    assert not preserves_projected_distances(np.eye(3), np.array([0.1, 0, 0]))
    assert not preserves_projected_distances(rotation_matrix([0, 0.3, 0]), np.zeros(3))
    for kind in checks.MOTION_KINDS:
        for _ in range(20):
            motion = checks.random_motion(rng, kind)
            assert preserves_projected_distances(*motion) == (kind in checks.INVARIANT_KINDS)
            x, y = checks.random_points(rng, 50), checks.random_points(rng, 50)
            change = checks.relative_change(motion, x, y).max()
            assert (change < 1e-9) == (kind in checks.INVARIANT_KINDS)
    with pytest.raises(ValueError, match="rotation matrix"):
        preserves_projected_distances(np.diag([1.0, 1.0, -1.0]), np.zeros(3))


@settings(max_examples=300, deadline=None)
@given(st.floats(1e-3, np.pi - 1e-3), st.floats(0, 2 * np.pi), st.floats(0.1, 10))
def test_counterexample_satisfies_47(theta, psi, radius):
    n = theta * np.array([0.0, np.cos(psi), np.sin(psi)])
    a, b, c = prop43_counterexample(n, radius=radius)
    R = rotation_matrix(n)
    ab, bc = projected_distance(a, b), projected_distance(b, c)
    assert projected_distance(R @ b, R @ c) == pytest.approx(ab, rel=1e-9)
    assert projected_distance(R @ a, R @ b) == pytest.approx(bc, rel=1e-9)
    assert ab > bc
    for p in (a, b, c):  # on the circle centred at 0 in the plane orthogonal to n, in front of the camera
        assert np.linalg.norm(p) == pytest.approx(radius) and abs(p @ n) < 1e-9 * radius and p @ I_HAT > 0
        assert (R @ p) @ I_HAT > 0
    assert len({tuple(np.round(p, 12)) for p in (a, b, c)}) == 3


@pytest.mark.parametrize("rotvec, match", [
    ([0.0, 0.0, 0.0], "0 < |n| < pi"),
    ([0.0, np.pi, 0.0], "0 < |n| < pi"),
    ([0.0, 4.0, 0.0], "0 < |n| < pi"),
    ([0.1, 1.0, 0.0], "orthogonal"),
    ([1.0, 0.0, 0.0], "orthogonal"),
    ([1.0, 2.0], "3-vector"),
    ([np.nan, 1.0, 0.0], "3-vector"),
])
def test_counterexample_rejects_rotations_outside_41(rotvec, match):
    with pytest.raises(ValueError, match=match):
        prop43_counterexample(rotvec)


def test_numeric_checks_pass_at_small_size():
    rng = np.random.default_rng(3)
    assert checks.check_prop41(rng, 30, 50)["holds"]
    assert checks.check_prop42(rng, 300)["holds"]
    assert checks.check_prop43(rng, 300)["holds"]
    assert checks.check_translation_in_proof(rng, 300)["holds"]
    assert checks.check_spherical(rng, 50)["holds"]


def test_prop42_check_would_catch_an_increase(monkeypatch):
    # with the premise reversed (rotating away from the axis), projected distances grow
    rng = np.random.default_rng(4)
    monkeypatch.setattr(checks, "rotation_matrix", lambda n: rotation_matrix(-np.asarray(n)))
    assert not checks.check_prop42(rng, 200)["holds"]


def test_symbolic_claims():
    d = symbolic.delta_derivatives()
    assert d["first_negative"] and d["second_positive"]
    assert symbolic.prop43_conditions()["holds"]
    r = symbolic.rotation_about_i()
    assert r["commutes"] and r["distance_preserved"]
    h = symbolic.half_turn_orthogonal_axis()
    assert h["same_projections"] is False and h["same_up_to_reflection"] and h["distance_preserved"]
    assert symbolic.translation_along_i()["same_depth_factor_holds"]


def test_symbolic_positivity_is_not_vacuous():
    p = sp.Symbol("p", nonnegative=True)
    assert symbolic._positive(1 + p)
    assert not symbolic._positive(p - 1)  # undecided: not proved
    assert not symbolic._positive(-1 - p)


def test_camera_geometry():
    cam = WideAngleCamera()
    g = cam.ground_point(np.array([100.0, 320.0]), np.array([250.0, 180.0]))
    assert np.allclose(g[:, 2], 0.0, atol=1e-9)
    assert np.allclose(cam.project(g), [[100.0, 250.0], [320.0, 180.0]])
    # the optical axis is pitched 45 degrees down: the centre pixel sees the road at y = height
    assert np.allclose(cam.ground_point(320.0, 180.0), [0, cam.height_m, 0], atol=1e-9)
    # the image edges are at ±75 degrees of azimuth in the equiangular image
    edge = cam.position + 10 * (np.cos(np.radians(75)) * cam.rotation[0] + np.sin(np.radians(75)) * cam.rotation[1])
    assert np.allclose(cam.project_spherical(edge), [cam.width, cam.height / 2])
    with pytest.raises(ValueError, match="hfov_deg"):
        WideAngleCamera(hfov_deg=180)
    with pytest.raises(ValueError, match="width"):
        WideAngleCamera(width=4)
    with pytest.raises(ValueError, match="height_m"):
        WideAngleCamera(height_m=-1)


def test_box_corners():
    corners = box_corners([1, 2, 0.75], (4.0, 2.0, 1.5), yaw=np.pi / 2)
    assert corners.shape == (8, 3)
    assert np.allclose(corners.mean(0), [1, 2, 0.75])
    assert np.allclose(np.ptp(corners, 0), [2.0, 4.0, 1.5])


def test_equiangular_image_is_shift_invariant_under_rotation_about_the_camera():
    sweep = rotation_sweep(WideAngleCamera(), [-60, -20, 0, 30, 70])
    assert np.allclose(sweep["spherical"]["area_px2"], sweep["spherical"]["area_px2"][2], rtol=1e-9)
    rect = np.asarray(sweep["rectilinear"]["area_px2"])
    assert rect[0] > 5 * rect[2] and rect[-1] > 5 * rect[2]


# --- Combined motions: judged on the composite, not factor by factor -----------------------------------

HALF_J, HALF_K = rotation_matrix([0, np.pi, 0]), rotation_matrix([0, 0, np.pi])
ZERO = np.zeros(3)


def _largest_pair_change(motion, seed=5, n=300):
    rng = np.random.default_rng(seed)
    return checks.relative_change(motion, checks.random_points(rng, n), checks.random_points(rng, n)).max()


def _pivot(theta, h):  # turn about ĵ through the point h î of the optical axis
    R = rotation_matrix([0, theta, 0])
    return R, (np.eye(3) - R) @ (h * I_HAT)


def test_two_half_turns_about_orthogonal_axes_compose_to_a_turn_about_the_axis():
    product = compose((HALF_K, ZERO), (HALF_J, ZERO))  # two non-trivial c2 factors
    assert np.allclose(product[0], rotation_matrix([np.pi, 0, 0]))  # a c1: the half-turn about î
    n1, n2 = np.array([0, 1.0, 0]), np.array([0, np.cos(0.4), np.sin(0.4)])
    at_angle = compose((rotation_matrix(np.pi * n2), ZERO), (rotation_matrix(np.pi * n1), ZERO))
    assert np.allclose(at_angle[0], rotation_matrix([0.8, 0, 0]))  # the turn by twice the angle
    for motion in (product, at_angle):
        assert checks.composite_witness(motion) is None and preserves_projected_distances(*motion)
        assert _largest_pair_change(motion) < 1e-9


H = rotation_matrix(np.pi * np.array([0, 0.6, 0.8]))
T = np.array([0.3, 0.2, -0.5])


@pytest.mark.parametrize("factors", [
    [(rotation_matrix([0, 0, 0.7]), ZERO), (rotation_matrix([0, 0, np.pi - 0.7]), ZERO)],  # two tilts: a half-turn
    [(np.eye(3), 0.8 * I_HAT), (rotation_matrix([1.1, 0, 0]), ZERO), (np.eye(3), -0.8 * I_HAT)],  # along, turn, back
    [(np.eye(3), T), (H, ZERO), (np.eye(3), -H.T @ T)],  # across and along, a half-turn, cancelled
    [compose((rotation_matrix([0.5, 0, 0]), ZERO), (_pivot(0.9, 2.0)[0].T, -_pivot(0.9, 2.0)[0].T @ _pivot(0.9, 2.0)[1])),
     _pivot(0.9, 2.0)],  # A·F⁻¹ and F
])
def test_forbidden_factors_whose_product_is_allowed(factors):
    assert all(checks.composite_witness(f) is not None for f in factors if not preserves_projected_distances(*f))
    assert sum(not preserves_projected_distances(*f) for f in factors) >= 2
    product = compose(*factors)
    assert checks.composite_witness(product) is None and preserves_projected_distances(*product)
    assert _largest_pair_change(product) < 1e-9


@pytest.mark.parametrize("motion", [
    _pivot(0.3, 1.5),  # the point 1.5 î stays put
    compose(_pivot(2.0, 4.0), (rotation_matrix([0.7, 0, 0]), ZERO)),
    checks._translate_then_tilt(0.6, -0.4),  # keeps the optical axis on one ray
    compose((np.eye(3), [0.2, -0.3, 0.1]), (np.eye(3), [0.4, 0, 0]), (rotation_matrix([0, 0.5, 0.2]), ZERO),
            (rotation_matrix([1.2, 0, 0]), ZERO)),  # c4·c3·c2·c1, all non-trivial
    (compose((rotation_matrix([0, 1e-3, 0]), ZERO), (rotation_matrix([0.9, 0, 0]), ZERO))[0], ZERO),  # small tilt
    (HALF_J @ rotation_matrix([0, 0, 0.05]), ZERO),  # near the half-turns
    compose((rotation_matrix([1.3, 0, 0]), ZERO), (np.eye(3), [0, 1e-4, 0])),  # allowed with a small translation
])
def test_forbidden_composites_are_flagged_with_a_witness(motion):
    assert not preserves_projected_distances(*motion)
    found = checks.composite_witness(motion)
    assert found is not None and found["change"] > 1e-5
    x, y = found["x"], found["y"]
    before, after = projected_distance(x, y), projected_distance(apply(motion, x), apply(motion, y))
    assert abs(after - before) > 1e-6 and after == pytest.approx(found["after"])
    assert min(abs(x[0]), abs(y[0]), abs(apply(motion, x)[0]), abs(apply(motion, y)[0])) > 1e-3
    if found["kind"] == "translation":
        assert before < 1e-12 and apply(motion, x)[0] > 0 and apply(motion, y)[0] > 0  # one ray, images in front
    assert _largest_pair_change(motion) > 1e-6


@settings(max_examples=300, deadline=None)
@given(quaternions, vectors, st.sampled_from([0.0, 1e-6, 1.0]))
def test_composite_witness_of_any_motion(q, t, scale):
    R, t = rot_from_quat(q), scale * t
    found = checks.composite_witness((R, t))
    assert (found is None) == preserves_projected_distances(R, t)
    if found is not None:
        x, y = found["x"], found["y"]
        assert found["change"] > 0 and x[0] != 0 and y[0] != 0
        assert abs(projected_distance(apply((R, t), x), apply((R, t), y)) - projected_distance(x, y)) > 0


def test_the_proofs_witnesses_are_blind_to_a_combined_motion():
    blind = checks.proof_blind_spot()
    assert min(blind["factor_sizes"].values()) > 0.5  # c4, c3 and c2 all non-trivial
    assert blind["proof_witness_change"] < 1e-9  # the Prop. 4.3 triplet and the axis pair see nothing
    assert blind["composite_witness_change"] > 0.1  # the composite's witness does
    R, t = blind["motion"]
    a, b, c = prop43_counterexample(rotation_vector(R))
    images = apply((R, t), np.array([a, b, c]))
    assert np.all(images[:, 0] > 0) and min(a[0], b[0], c[0]) > 0  # all in front of the camera
    assert projected_distance(apply((R, t), 3 * I_HAT), apply((R, t), 7 * I_HAT)) < 1e-12


def test_search_finds_small_changes_only_for_small_forbidden_parts():
    rng = np.random.default_rng(7)
    x, y = checks.random_points(rng, 60), checks.random_points(rng, 60)
    assert checks.search_smallest_change(rng, x, y, 1e-12, False, 1) < 1e-9  # not vacuous: near-allowed is found
    for flip in (False, True):
        assert checks.search_smallest_change(rng, x, y, 1e-2, flip, 2) > 1e-3


def test_combined_check_passes_and_catches_a_classifier_that_ignores_translations(monkeypatch):
    result = checks.check_combined(np.random.default_rng(6), 20, 40, n_starts=1, progress=False)
    assert result["holds"] and result["allowed_products"]["holds"] and result["largest_violation"] < 1e-9
    assert result["proof_blind_spot"]["proof_witnesses_blind"] and result["smallest_largest_change"] > 1e-5
    monkeypatch.setattr(checks, "preserves_projected_distances",
                        lambda R, t, atol=1e-9: abs(abs(R[0, 0]) - 1.0) <= atol)
    assert not checks.check_combined(np.random.default_rng(6), 20, 40, n_starts=1, progress=False)["holds"]


def test_combined_arguments_are_checked():
    rng = np.random.default_rng(8)
    with pytest.raises(ValueError, match="n_transforms must be a positive integer"):
        checks.check_combined(rng, 0)
    with pytest.raises(ValueError, match="n_pairs must be a positive integer"):
        checks.check_combined(rng, 5, 1.5)
    with pytest.raises(ValueError, match="n_starts must be a positive integer"):
        checks.check_combined(rng, 5, 5, n_starts=0)
    with pytest.raises(ValueError, match="D must be a positive number"):
        checks.composite_witness((np.eye(3), np.ones(3)), D=0)
    with pytest.raises(ValueError, match="rotation matrix"):
        checks.composite_witness((np.diag([1.0, 1, -1]), ZERO))
    with pytest.raises(ValueError, match="kind must be one of"):
        checks.combined_motion(rng, "twist")
    with pytest.raises(ValueError, match="size must be a positive number"):
        checks.search_smallest_change(rng, np.ones((2, 3)), np.ones((2, 3)), 0.0, False, 1)


def test_symbolic_combined_motions():
    result = symbolic.combined_motions()
    assert result["holds"]
    ray = result["translation"]
    assert ray["before_is_zero"] and ray["after_formula_holds"] and ray["zero_only_if_parallel"]
    assert ray["images_in_front"] and ray["candidates_in_general_position"]
    values = {"a2": 0.3, "a3": -0.7, "t1": 0.4, "t2": -0.2, "t3": 0.9, "lambda": 1.8, "D": 1.0}
    a, t, lam = np.array([1, 0.3, -0.7]), np.array([0.4, -0.2, 0.9]), 1.8  # the formula, against numpy
    numeric = projected_distance(lam * a + t, 2 * lam * a + t) ** 2
    assert float(ray["after"].subs({sp.Symbol(k, real=True) if k[0] in "at" else sp.Symbol(k, positive=True): v
                                    for k, v in values.items()})) == pytest.approx(numeric)
    assert result["tilt"]["maps_to_c2_images"] and result["tilt"]["inverse_c1_keeps_distance"]
    assert result["allowed"]["R î = î"] and result["allowed"]["R î = -î"]
    gap = result["proof_gap"]
    assert gap["c3_c2_moves_axis_points"] and gap["translate_then_turn_keeps_axis_pairs"]
    assert gap["translate_then_turn_factors"]["c4"] != sp.zeros(3, 1)


def test_rotation_plane_coordinates_along_m_and_i():
    from thesislib.projection import rotation_plane_coordinates

    n = 0.5 * np.array([0.0, 0.0, 1.0])  # m = î × ẑ = -ĵ
    assert rotation_plane_coordinates([2.0, 3.0, 7.0], n) == (-3.0, 2.0)
    along_m, depth = rotation_plane_coordinates(np.array([[1.0, 1.0, 0.0], [0.0, -2.0, 5.0]]), n)
    np.testing.assert_array_equal(along_m, [-1.0, 2.0])
    np.testing.assert_array_equal(depth, [1.0, 0.0])
    a, b, c = prop43_counterexample(np.radians(100.0) * np.array([0.0, 0.0, 1.0]))
    x, y = rotation_plane_coordinates(np.stack([a, b, c]), [0.0, 0.0, 1.0])
    np.testing.assert_allclose(x ** 2 + y ** 2, 1.0)  # on the unit circle of that plane
    with pytest.raises(ValueError, match="orthogonal"):
        rotation_plane_coordinates([1.0, 0.0, 0.0], [1.0, 0.0, 0.0])


def test_points_in_rotation_plane_are_read_back_and_the_rotation_adds_its_angle():
    from thesislib.projection import points_in_rotation_plane, rotation_plane_coordinates

    n = np.radians(30.0) * np.array([0.0, 0.6, 0.8])  # orthogonal to î
    angles = np.radians([20.0, 45.0])
    b, c = points_in_rotation_plane(n, angles, radius=2.0)
    x, y = rotation_plane_coordinates(np.stack([b, c]), n)
    np.testing.assert_allclose(np.arctan2(y, x), angles)
    np.testing.assert_allclose(np.hypot(x, y), 2.0)
    R = rotation_matrix(n)
    turned = points_in_rotation_plane(n, angles + np.radians(30.0), radius=2.0)
    np.testing.assert_allclose(np.stack([R @ b, R @ c]), turned, atol=1e-12)
    # Proposition 4.2's premise holds (both still on the m side after the turn): the gap shrinks
    assert projected_distance(R @ b, R @ c) < projected_distance(b, c)
    # by Δ(ε) = D / tan ε along m
    assert projected_distance(b, c) == pytest.approx(1 / np.tan(angles[0]) - 1 / np.tan(angles[1]))
    with pytest.raises(ValueError, match="orthogonal"):
        points_in_rotation_plane([0.3, 0.0, 0.0], angles)
    with pytest.raises(ValueError, match="radius"):
        points_in_rotation_plane(n, angles, radius=0.0)
