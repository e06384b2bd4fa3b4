"""Notebook 07's views of a box, camera poses and distance modules, against hand-made cases."""

import numpy as np
import pytest
import torch

from thesislib.camera import WideAngleCamera
from thesislib.traffic.sim.poses import SHIFTED, PoseRanges, camera_from_vector, pose_vector
from thesislib.traffic.views.modules import ViewDistanceModule, pixel_branch_parameters
from thesislib.traffic.views.sampling import (box_rays, box_views, cap_directions, direction_pixels, normalised_directions,
                                              planar_pixels, sample_cells, view_frames)


def _render(camera, environment):
    """The rectilinear image of a world seen only by direction (a far-away scene): (1, 3, H, W)."""
    u, v = np.meshgrid(np.arange(camera.width) + 0.5, np.arange(camera.height) + 0.5)
    value = environment(camera.ray(u, v))
    return torch.as_tensor(np.repeat(value[None, None], 3, axis=1), dtype=torch.float32)


def _box_of(camera, direction, half_angle_deg=2.0):
    """The image box of a small far object seen along ``direction`` (its 3D corners projected)."""
    direction = direction / np.linalg.norm(direction)
    helper = np.cross(direction, [0.0, 0.0, 1.0])
    helper /= np.linalg.norm(helper)
    other = np.cross(direction, helper)
    t = np.tan(np.radians(half_angle_deg))
    corners = [camera.position + 500 * (direction + t * (a * helper + b * other)) for a in (-1, 1) for b in (-1, 1)]
    p = camera.project(np.array(corners))
    return np.array([[p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()]])


def test_normalised_view_is_the_identity_on_the_optical_axis():
    camera = WideAngleCamera()
    size = 9
    cu, cv = camera.centre
    box = np.array([[cu - 10, cv - 6, cu + 10, cv + 6]])
    frames, _ = view_frames(camera, box)
    assert np.allclose(frames[0], camera.rotation)  # no roll: the world's vertical is the camera's up
    radius = np.array([np.arctan((size / 2) / camera.focal_px)])  # the real camera's intrinsics
    pixels = camera.project(camera.position + normalised_directions(frames, radius, size)[0])
    offsets = np.arange(size) + 0.5 - size / 2
    assert np.allclose(pixels[..., 0], cu + offsets[None, :], atol=1e-6)
    assert np.allclose(pixels[..., 1], cv + offsets[:, None], atol=1e-6)


@pytest.mark.parametrize("u, v", [(60.0, 40.0), (600.0, 300.0), (320.0, 20.0)])
def test_normalised_view_centres_the_box_centre_ray(u, v):
    camera = WideAngleCamera(pitch_deg=35.0, yaw_deg=120.0)
    box = np.array([[u - 8, v - 5, u + 8, v + 5]])
    frames, radius = view_frames(camera, box)
    centre = normalised_directions(frames, radius, 7)[0, 3, 3]  # the middle pixel of an odd view
    assert np.allclose(centre, box_rays(camera, box)[0, 0], atol=1e-9)
    assert np.allclose(frames[0] @ frames[0].T, np.eye(3), atol=1e-9)


def test_a_bright_dot_at_the_ray_lands_at_the_caps_pole_when_stretched():
    camera = WideAngleCamera(yaw_deg=30.0)
    direction = camera.ray(500.0, 120.0)
    dot = lambda d: np.exp(-np.sum((d - direction) ** 2, axis=-1) / (2 * np.radians(0.6) ** 2))
    image = _render(camera, dot)
    box = torch.as_tensor(_box_of(camera, direction, 3.0), dtype=torch.float32)
    cap = box_views("spherical", image, [0], box, [camera], size=16, spherical_map="stretched")[0, 0]
    rows = cap.mean(1)
    assert int(rows.argmax()) == 0 and rows[0] > 5 * rows[4:].max()
    frames, radius = view_frames(camera, box.numpy())
    first_ring = cap_directions(frames, 8, radius=radius)[0, 0]
    angles = np.arccos(np.clip(first_ring @ frames[0, 0], -1, 1))  # from the box's centre ray
    assert np.allclose(angles, radius[0] / 32, atol=1e-9)  # beta_0 = pi / (4b) of pi, scaled to the cap


@pytest.mark.parametrize("alpha_deg, azimuth_deg, b", [(20.0, 0.0, 16), (34.0, 90.0, 16), (9.0, 200.0, 16),
                                                        (30.0, 45.0, 8), (14.0, 250.0, 8)])
def test_a_bright_dot_at_angle_alpha_from_the_ray_lands_at_polar_angle_alpha(alpha_deg, azimuth_deg, b):
    """The isometric spherical view: the grid's polar angle is the true angle from the box's ray,
    its azimuth the turn about the ray from the view's up (towards its right)."""
    camera = WideAngleCamera(pitch_deg=40.0, yaw_deg=30.0)
    box = np.array([[300.0, 170.0, 330.0, 190.0]])
    frames, _ = view_frames(camera, box)
    forward, right, up = frames[0]
    a, t = np.radians(alpha_deg), np.radians(azimuth_deg)
    direction = np.cos(a) * forward + np.sin(a) * (np.cos(t) * up + np.sin(t) * right)
    dot = lambda d: np.exp(-np.sum((d - direction) ** 2, axis=-1) / (2 * np.radians(1.5) ** 2))
    view = box_views("spherical", _render(camera, dot), [0], torch.as_tensor(box, dtype=torch.float32), [camera],
                     size=2 * b)[0, 0].numpy()
    j, k = np.unravel_index(view.argmax(), view.shape)
    beta, alpha = np.pi * (2 * j + 1) / (4 * b), 2 * np.pi * k / (2 * b)  # the grid's point of that cell
    assert abs(np.degrees(beta) - alpha_deg) <= 180 / (4 * b) + 1e-9  # within half a polar cell
    assert abs((np.degrees(alpha) - azimuth_deg + 180) % 360 - 180) <= 360 / (4 * b) + 1e-9
    directions = cap_directions(frames, b)[0]
    assert np.allclose(np.arccos(np.clip(directions @ forward, -1, 1)),
                       (np.pi * (2 * np.arange(2 * b) + 1) / (4 * b))[:, None], atol=1e-9)  # isometric


def test_direction_pixels_is_the_cameras_projection():
    rng = np.random.default_rng(0)
    cameras = [WideAngleCamera(pitch_deg=p, yaw_deg=y, position=np.array([x, 2.0, h]))
               for p, y, x, h in ((35.0, 10.0, 1.0, 8.0), (55.0, 250.0, -3.0, 14.0))]
    directions = rng.normal(size=(2, 5, 7, 3))
    directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
    got = direction_pixels(cameras, directions)
    want = np.stack([c.project(c.position + d) for c, d in zip(cameras, directions)])
    assert np.array_equal(np.isnan(got), np.isnan(want)) and np.allclose(got[~np.isnan(got)], want[~np.isnan(want)])


def test_the_planar_view_samples_as_roi_align_inside_the_image():
    """One sampler: the planar view's four taps per cell are roi_align's (sampling_ratio=2,
    aligned) for a box inside the image; outside it, every view reads zeros."""
    from thesislib.traffic.dataset import crop_boxes

    image = torch.rand(1, 3, 40, 60, generator=torch.Generator().manual_seed(0))
    box = np.array([[10.3, 7.8, 31.6, 25.1]])
    ours = sample_cells(image, [0], planar_pixels(box, 8, margin=1.0, taps=2), 2)
    assert torch.allclose(ours, crop_boxes(image, [0], torch.as_tensor(box, dtype=torch.float32), size=8), atol=1e-5)
    outside = sample_cells(image, [0], planar_pixels(np.array([[70.0, 50.0, 90.0, 70.0]]), 4, taps=2), 2)
    assert float(outside.abs().max()) == 0.0


def test_turning_the_camera_about_its_centre_leaves_the_turned_views_of_a_ray():
    """Two cameras at one place, turned apart, and a box centred on the same ray in each: the view
    frames agree, and at one radius the normalised and spherical views agree up to resampling,
    while the planar crops do not. (How the 2D box of a real object changes as the camera turns,
    and with it the radius, is outside this test.)"""
    environment = lambda d: 0.5 + 0.25 * np.sin(60 * d[..., 0]) * np.cos(50 * d[..., 1]) + 0.2 * np.sin(45 * d[..., 2])
    a = WideAngleCamera(pitch_deg=40.0, yaw_deg=10.0)
    b = WideAngleCamera(pitch_deg=55.0, yaw_deg=60.0)
    direction = a.ray(420.0, 220.0)
    views, frames_of = {}, {}
    for name, camera in (("a", a), ("b", b)):
        u, v = camera.project(camera.position + direction)
        box = np.array([[u - 6, v - 6, u + 6, v + 6]])
        frames_of[name], _ = view_frames(camera, box)
        image = _render(camera, environment)
        radius = np.radians([4.0])
        views[name] = {
            "normalised": sample_cells(image, [0], direction_pixels([camera], normalised_directions(
                frames_of[name], radius, 16)), 1)[0],
            "spherical": sample_cells(image, [0], direction_pixels([camera], cap_directions(
                frames_of[name], 8, radius=radius)), 1)[0],
            "planar": box_views("planar", image, [0], torch.as_tensor(box, dtype=torch.float32), [camera], size=16)[0]}
    assert np.allclose(frames_of["a"], frames_of["b"], atol=1e-9)
    gap = {v: float((views["a"][v] - views["b"][v]).abs().mean()) for v in views["a"]}
    spread = float(views["a"]["normalised"].std())
    assert gap["normalised"] < 0.1 * spread and gap["spherical"] < 0.1 * spread
    assert gap["planar"] > 3 * max(gap["normalised"], gap["spherical"])


def test_pose_sets_are_disjoint_and_within_their_ranges():
    ranges = PoseRanges()
    limits = {"seen": (6, 15, 30, 60), "unseen": (9, 12, 40, 50), "extrapolated": (15, 20, 60, 70),
              "all": (6, 20, 30, 70)}
    for pose_set, (h0, h1, p0, p1) in limits.items():
        cameras = [ranges.camera(s, pose_set) for s in range(200)]
        others = [o for o in ("seen", "unseen", "extrapolated") if o != pose_set and pose_set != "all"]
        assert all(ranges.contains(c, pose_set) and not any(ranges.contains(c, o) for o in others) for c in cameras)
        assert all(h0 <= c.height_m <= h1 and p0 <= c.pitch_deg <= p1 and 0 <= c.yaw_deg < 360 for c in cameras)
        nearest = [np.linalg.norm(ranges.corners() - c.position[:2], axis=1).min() for c in cameras]
        assert max(nearest) <= ranges.pole_offset_m + 1e-9  # every pole stands near a corner of the crossing
    every = [ranges.camera(s, "all") for s in range(300)]  # the reference's poses: a third from each set
    assert all(70 < sum(ranges.contains(c, o) for c in every) < 130 for o in ("seen", "unseen", "extrapolated"))
    assert all(ranges.contains(c, "all") for c in every)
    extrapolated = [ranges.camera(s, "extrapolated") for s in range(50)]
    assert min(c.height_m for c in extrapolated) >= 15 and min(c.pitch_deg for c in extrapolated) >= 60
    camera = ranges.camera(3, "seen")
    assert np.allclose(pose_vector(ranges.camera(3, "seen")), pose_vector(camera))  # the same seed, the same camera
    assert np.allclose(pose_vector(camera_from_vector(pose_vector(camera))), pose_vector(camera))
    assert np.allclose(camera_from_vector(pose_vector(camera)).rotation, camera.rotation)


def test_steeper_and_taller_are_the_seen_cameras_with_one_value_moved():
    ranges = PoseRanges()
    assert SHIFTED == {"steeper": "pitch_deg", "taller": "height_m"}
    for s in range(100):
        seen, steeper, taller = (ranges.camera(s, p) for p in ("seen", "steeper", "taller"))
        assert (steeper.height_m, steeper.yaw_deg) == (seen.height_m, seen.yaw_deg)
        assert np.array_equal(steeper.position, seen.position) and 60 <= steeper.pitch_deg <= 70
        assert (taller.pitch_deg, taller.yaw_deg) == (seen.pitch_deg, seen.yaw_deg)
        assert np.array_equal(taller.position[:2], seen.position[:2]) and taller.position[2] == taller.height_m
        assert 15 <= taller.height_m <= 20
        assert ranges.contains(steeper, "steeper") and not ranges.contains(steeper, "seen")
        assert ranges.contains(taller, "taller") and not ranges.contains(taller, "extrapolated")
    # the moved value keeps its place: the seen bands' ends go to the extrapolated band's ends, in order
    assert ranges._moved("pitch_deg", 30.0) == 60.0 and ranges._moved("pitch_deg", 60.0) == pytest.approx(70.0)
    assert ranges._moved("pitch_deg", 40.0) == pytest.approx(65.0)  # the end of the first seen third: half-way
    pitches = [ranges.camera(s, "seen").pitch_deg for s in range(30)]
    moved = [ranges.camera(s, "steeper").pitch_deg for s in range(30)]
    assert np.array_equal(np.argsort(pitches), np.argsort(moved))


@pytest.mark.parametrize("make, match", [
    (lambda: PoseRanges(height_m=(15.0, 6.0)), "height_m must have low < high"),
    (lambda: PoseRanges(pitch_deg=(30.0, 95.0)), r"pitch_deg\[1\] must be a number in \[5, 85\]"),
    (lambda: PoseRanges(pole_offset_m=-1.0), "pole_offset_m must be"),
    (lambda: PoseRanges(height_m=(6.0, 25.0)), r"extrapolated_height_m must lie above height_m's top \(25.0\)"),
    (lambda: PoseRanges().camera(0, "familiar"), "pose_set must be one of seen, unseen"),
    (lambda: ViewDistanceModule("fisheye"), "view must be one of planar, normalised, spherical, none"),
    (lambda: ViewDistanceModule("planar", box_input="gps"), "box_input must be one of pixels, rays"),
    (lambda: ViewDistanceModule("spherical", crop_size=12), "crop_size must be a multiple of 8"),
    (lambda: box_views("fisheye", torch.zeros(1, 3, 8, 8), [0], torch.zeros(1, 4), [None]), "view must be one of"),
])
def test_bad_arguments_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_notebook_07_checks_its_parameters():
    from thesislib.profiles import resolve_notebook

    with pytest.raises(ValueError, match="crop_size must be a multiple of 8"):
        resolve_notebook("07_spherical_distances", "smoke", crop_size=12)
    with pytest.raises(ValueError, match=r"margin must be a number in \[1, 4\]"):
        resolve_notebook("07_spherical_distances", "smoke", margin=0.5)


def test_pixel_branches_have_about_the_same_parameters():
    counts = {v: pixel_branch_parameters(ViewDistanceModule(v)) for v in ("planar", "normalised", "spherical")}
    assert max(counts.values()) <= 1.1 * min(counts.values())
    assert pixel_branch_parameters(ViewDistanceModule("none")) == 0  # rays_only: zero pixel features
    assert pixel_branch_parameters(ViewDistanceModule("whole_frame_planar")) == counts["planar"]  # the same layers
    assert pixel_branch_parameters(ViewDistanceModule("whole_frame")) == counts["spherical"]


def test_a_module_trains_on_frames_with_poses(tmp_path):
    from thesislib.traffic import VehiclePairs, generate_dataset
    from thesislib.traffic.sim.frames import dataset_folder
    from thesislib.traffic.distance import TrainConfig, evaluate, train
    from thesislib.traffic.sim.scene import intersection_camera

    ranges = PoseRanges()
    folder = generate_dataset(tmp_path, n_frames=8, seed=5, workers=1, poses=(ranges, "unseen"), progress=False)
    keys = {dataset_folder(tmp_path, 5, intersection_camera(), 30.0, p).name for p in
            (None, (ranges, "seen"), (ranges, "unseen"), (PoseRanges(pole_offset_m=1.0), "unseen"))}
    assert len(keys) == 4 and folder.name in keys
    quick = dataset_folder(tmp_path, 5, intersection_camera(), 30.0, (ranges, "unseen"), visible_fraction=False)
    assert quick != folder
    with pytest.raises(ValueError, match="visible_fraction must be True or False"):
        generate_dataset(tmp_path, n_frames=8, seed=5, visible_fraction="no")
    data = VehiclePairs(folder)
    assert len(data.cameras) == 8 and all(ranges.contains(c, "unseen") for c in data.cameras)
    assert len({round(c.yaw_deg, 6) for c in data.cameras}) == 8
    sub = data.subset([5, 2])  # a run's draw from a pool: frames 5 and 2, renumbered 0 and 1
    assert sub.n_frames == 2 and sub.cameras[0] is data.cameras[5] and torch.equal(sub.rgb[1], data.rgb[2])
    for new, old in ((0, 5), (1, 2)):
        assert np.allclose(sorted(sub.distance_m[sub.frame_pairs[new]]), sorted(data.distance_m[data.frame_pairs[old]]))
        assert np.allclose(sorted(sub.closest_m[sub.frame_pairs[new]]), sorted(data.closest_m[data.frame_pairs[old]]))
    with pytest.raises(ValueError, match="frames must be distinct indices in"):
        data.subset([1, 1])
    for view in ("normalised", "spherical", "whole_frame", "whole_frame_planar"):
        torch.manual_seed(0)
        model = ViewDistanceModule(view)
        model.fit_targets(data)
        history = train(model, data, data, TrainConfig(epochs=2, restart_epochs=2), seed=0)
        assert history["total_epochs"] == 2 and np.isfinite(history["best_val_mae_m"])
        again = evaluate(model, data, 0.2, seed=3)
        assert np.array_equal(again["err_d"], evaluate(model, data, 0.2, seed=3)["err_d"])
        fresh = data.subset(range(8))  # a new data set of the same frames: its pyramids computed anew
        assert np.array_equal(again["err_d"], evaluate(model, fresh, 0.2, seed=3)["err_d"])
    import thesislib.traffic.dataset as dataset_module

    tight = data.subset(range(8))  # a budget of two more frames: the rest converted anew, the same values
    frame_bytes = 3 * data.image_size[0] * data.image_size[1] * 4
    dataset_module.FLOAT_FRAMES_BUDGET, budget = dataset_module._float_bytes + 2 * frame_bytes, \
        dataset_module.FLOAT_FRAMES_BUDGET
    try:
        images = [tight.float_frame(f) for f in range(4)]
        assert tight.float_frame(0) is images[0] and tight.float_frame(3) is not images[3]
        assert all(torch.equal(a, b) for a, b in zip(images, data.float_images(range(4))))
    finally:
        dataset_module.FLOAT_FRAMES_BUDGET = budget


def test_the_view_modules_are_distance_modules_built_by_their_parent():
    """ViewDistanceModule runs DistanceModule's constructor (it once skipped it and rebuilt the
    layers by hand): the parent's attributes are there, and a seed gives the same weights, in the
    same order, as building the box branch, then the view's pixel branch, then the head by hand."""
    import torch
    from torch import nn

    from thesislib.traffic.distance import DistanceModule
    from thesislib.traffic.views.modules import SphericalBranch, ViewDistanceModule

    torch.manual_seed(0)
    model = ViewDistanceModule("spherical", "rays", crop_size=16, width=8)
    assert isinstance(model, DistanceModule) and model.use_pixels and model.crop_size == 16 and model.width == 8
    torch.manual_seed(0)
    d_bbox = nn.Sequential(nn.Linear(18, 8), nn.ReLU(), nn.Linear(8, 8), nn.ReLU(), nn.Linear(8, 8), nn.ReLU())
    d_pixels = SphericalBranch(8, 8)
    hand = DistanceModule(True, crop_size=16, width=8)  # its own branches are replaced below; only the head counts
    torch.manual_seed(0)
    nn.Sequential(nn.Linear(18, 8), nn.ReLU(), nn.Linear(8, 8), nn.ReLU(), nn.Linear(8, 8), nn.ReLU())
    SphericalBranch(8, 8)
    hand._add_head(8, (640, 360))
    for name, value in model.d_bbox.state_dict().items():
        assert torch.equal(value, d_bbox.state_dict()[name])
    for name, value in model.d_pixels.state_dict().items():
        assert torch.equal(value, d_pixels.state_dict()[name])
    for name, value in model.d_head.state_dict().items():
        assert torch.equal(value, hand.d_head.state_dict()[name])


def test_the_spherical_readouts_keep_or_pool_the_turn_about_the_ray():
    from thesislib.traffic.views.modules import so3_readout

    n = 8
    alpha = 2 * np.pi * np.arange(n) / n
    turn = torch.as_tensor(np.cos(alpha[:, None] + alpha[None, :]), dtype=torch.float32)  # f(alpha + gamma)
    x = torch.zeros(1, 1, n, n, n)
    x[0, 0, 0] = 2.0 + turn  # at the first polar angle: depends on the turn alone
    assert float(so3_readout(x, "identity")) == pytest.approx(3.0, abs=1e-6)  # read at no turn: f(0) = 2 + 1
    assert float(so3_readout(x, "roll")) == pytest.approx(2.0, abs=1e-6)  # pooled over the turn
    with pytest.raises(ValueError, match="readout must be one of identity, roll, integral"):
        so3_readout(x, "max")


def test_early_stopping_stops_once_patience_runs_out(tmp_path):
    from thesislib.traffic import VehiclePairs, generate_dataset
    from thesislib.traffic.distance import TrainConfig, train

    data = VehiclePairs(generate_dataset(tmp_path, n_frames=4, seed=2, workers=1, poses=(PoseRanges(), "seen"),
                                         progress=False))
    model = ViewDistanceModule("none")
    model.fit_targets(data)
    history = train(model, data, data, TrainConfig(epochs=10, lr=1e-12, weight_decay=0.0, patience=2), seed=0)
    assert history["best_epoch"] == 1 and history["epochs_run"] == 3 and history["total_epochs"] == 10


def test_the_runs_pair_their_arms_and_draw_their_own_frames():
    from thesislib.profiles import resolve_notebook
    from thesislib.traffic.views.modules import (ARMS, PRIMARY_ARMS, SECONDARY_ARMS, chosen_rates, pilot_runs,
                                                 planned_view_runs, view_datasets)

    params = resolve_notebook("07_spherical_distances", "smoke", runs=3, secondary_runs=2, pool_frames=40,
                              n_train_frames=10, reference_arms="planar,spherical", whole_frame_runs=1)
    pools = {"seen": ("/tmp/pool_seen", 40), "all": ("/tmp/pool_all", 40)}
    validation = {"seen": ("/tmp/val_seen", 8), "all": ("/tmp/val_all", 8)}
    params = {**params, "n_val_frames": 5}
    planned = planned_view_runs(params, {arm: 0.004 for arm in ARMS}, pools, validation)
    labels = [label for label, _ in planned]
    assert labels.count(("planar", "all", 2)) == 1 and ("normalised", "seen", 2) not in labels  # fewer runs
    assert {a for a, p, k in labels if p == "seen" and k == 0} == set(ARMS)
    assert {a for a, p, k in labels if p == "seen" and k == 1} == set(PRIMARY_ARMS + SECONDARY_ARMS)
    frames = {label: job.spec["train_frames"] for label, job in planned}
    checks = {label: job.spec["validation_frames"] for label, job in planned}
    assert len({tuple(f) for (a, p, k), f in checks.items() if k == 0}) == 1  # one validation draw per run
    assert checks[("planar", "seen", 0)] != checks[("planar", "seen", 1)]
    assert all(len(f) == params["n_val_frames"] and max(f) < 8 for f in checks.values())
    for k in range(3):
        drawn = {tuple(f) for (a, p, run), f in frames.items() if run == k}
        assert len(drawn) == 1  # every arm of run k, and its references, take the same frame indices
        assert all(len(f) == 10 and len(set(f)) == 10 and max(f) < 40 for f in drawn)
    assert frames[("planar", "seen", 0)] != frames[("planar", "seen", 1)]  # a pose sample per run
    assert {job.spec["train"][0].rsplit("/", 1)[-1] for (a, p, k), job in planned if p == "all"} == {"pool_all"}
    sets = view_datasets(params)
    assert {sets[f"test_{t}"][2] for t in ("seen", "unseen", "extrapolated")} == {4 * params["seed"] + 2}
    assert sets["pool_seen"][2] == sets["pool_all"][2] and sets["pool_all"][0] == "all"
    pilots = pilot_runs(params, PRIMARY_ARMS, pools, validation)
    assert len(pilots) == 2 * len(PRIMARY_ARMS) and all(j.spec["seed"] == params["seed"] + 1000 for j in pilots)
    assert all(j.spec["config"]["epochs"] == params["pilot_epochs"] for j in pilots)
    errors = iter([3.0, 2.0, 1.0, 1.0, 2.0, 2.5])  # rays_only: 0.004 wins; planar: a tie goes to 0.002
    results = [{"history": {"best_val_mae_m": next(errors)}} for _ in pilots]
    rates = chosen_rates(params, PRIMARY_ARMS, pilots, results)
    assert [rates[a]["lr"] for a in PRIMARY_ARMS] == [0.004, 0.002, 0.002]


def test_the_whole_frame_sphere_agrees_with_the_lens_model():
    """Each grid cell of the whole-frame sphere reads the frame where the lens model puts its
    direction: a bright dot rendered along a cell's direction peaks in that cell, and the cells'
    pixels go back to their directions through the camera's rays."""
    from thesislib.traffic.views.modules import WholeFrameSpherical

    camera = WideAngleCamera(pitch_deg=42.0, yaw_deg=75.0)
    branch = WholeFrameSpherical(8, 16)
    directions = cap_directions(camera.rotation[None], 16)[0]  # the cells' centres, (32, 32, 3)
    pixels = direction_pixels([camera], directions[None])[0]
    seen = np.all(np.isfinite(pixels), -1) & (pixels[..., 0] > 0) & (pixels[..., 0] < camera.width) & \
        (pixels[..., 1] > 0) & (pixels[..., 1] < camera.height)
    back = camera.ray(pixels[seen][:, 0], pixels[seen][:, 1])
    assert seen.sum() > 100 and np.allclose(back, directions[seen], atol=1e-9)
    for j, k in ((3, 5), (6, 20), (9, 30)):
        if not seen[j, k]:
            continue
        target = directions[j, k]
        dot = lambda d: np.exp(-np.sum((d - target) ** 2, axis=-1) / (2 * np.radians(1.0) ** 2))
        sphere = branch.sphere(_render(camera, dot), [camera])[0, 0].numpy()
        assert np.unravel_index(sphere.argmax(), sphere.shape) == (j, k)


def test_whole_frame_pooling_covers_the_box_and_sums_to_one():
    from thesislib.traffic.views.modules import WholeFrameSpherical

    camera = WideAngleCamera(pitch_deg=35.0)
    branch = WholeFrameSpherical(8, 16)
    poles = cap_directions(camera.rotation[None], 8)[0]
    u, v = camera.project(camera.position + poles[4, 3])
    boxes = np.array([[u - 3, v - 3, u + 3, v + 3], [u - 40, v - 30, u + 40, v + 30]])
    weights = branch.pooling(np.array([0, 0]), boxes, [camera]).numpy()
    assert np.allclose(weights.sum((1, 2)), 1.0)
    assert weights[0, 4, 3] > 0  # the pole at the small box's centre ray (the nearest one, at least)
    assert (weights[1] > 0).sum() > (weights[0] > 0).sum()  # a larger box pools over more poles


def test_coarse_cells_average_their_area_instead_of_aliasing():
    """A checkerboard of one-pixel squares seen through cells 12 pixels wide: every cell reads about
    its mean, 0.5, where point samples would read 0 or 1 (the pyramid of sample_cells)."""
    from thesislib.traffic.views.sampling import tap_levels

    checker = torch.as_tensor((np.indices((64, 96)).sum(0) % 2)[None, None].repeat(3, 1), dtype=torch.float32)
    box = np.array([[0.0, 0.0, 96.0, 64.0]])
    pixels = planar_pixels(box, 8, margin=1.0, taps=2)
    assert set(np.unique(tap_levels(pixels))) == {2}  # taps 6 and 4 pixels apart: the level of 4 x 4 means
    cells = sample_cells(checker, [0], pixels, 2)
    assert float((cells - 0.5).abs().max()) < 0.02
    assert tap_levels(planar_pixels(box, 64, margin=1.0, taps=2)).max() == 0  # fine taps read the frame itself


def test_a_cached_pyramid_gives_the_cells_of_one_computed_per_call():
    """sample_cells reads the same levels from cached_pyramids as it computes itself, bit for bit,
    for every view, and the cache computes each frame's pyramid once."""
    from thesislib.traffic.views import sampling as views

    class Frames:  # the part of VehiclePairs that the cache reads
        calls = 0

        def __init__(self, images):
            self.images, self.kept = images, {}

        def float_frame(self, frame):
            if frame not in self.kept:
                Frames.calls += 1
                self.kept[frame] = self.images[frame]
            return self.kept[frame]

    torch.manual_seed(0)
    images = torch.rand(3, 3, 90, 160)
    cameras = [WideAngleCamera(width=160, height=90, hfov_deg=150.0, pitch_deg=30.0, yaw_deg=yaw)
               for yaw in (0.0, 40.0, 80.0)]
    boxes = torch.tensor([[10.0, 20.0, 60.0, 50.0], [70.0, 30.0, 150.0, 85.0], [40.0, 10.0, 44.0, 14.0]])
    data = Frames(images)
    pyramids = views.cached_pyramids(data, [0, 1, 2])
    assert views.cached_pyramids(data, [2, 0, 1])[0] is pyramids[2] and Frames.calls == 3
    for view in views.VIEWS:
        plain = box_views(view, images, [0, 1, 2], boxes, cameras, size=8)
        cached = box_views(view, None, [0, 1, 2], boxes, cameras, size=8, pyramids=pyramids)
        assert torch.equal(plain, cached), view


def test_the_sampler_gives_the_cells_of_the_path_it_replaced(repo):
    """Bit for bit, every view: each tap at its own level from a cached pyramid against the replaced
    path (pyramid per call, every tap at every level, kept by torch.where; in bench_views.py)."""
    import importlib.util

    from thesislib.traffic.views.sampling import VIEWS, frame_pyramid

    path = repo / "benchmarks" / "bench_views.py"
    spec = importlib.util.spec_from_file_location("bench_views", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    torch.manual_seed(1)
    images = torch.rand(2, 3, 120, 200)
    cameras = [WideAngleCamera(width=200, height=120, hfov_deg=150.0, pitch_deg=20.0, yaw_deg=y) for y in (0.0, 60.0)]
    boxes = torch.tensor([[5.0, 5.0, 150.0, 100.0], [90.0, 50.0, 98.0, 56.0], [0.0, 60.0, 60.0, 120.0]])
    index = [0, 1, 1]
    pyramids = [[images[i]] + [level[i] for level in frame_pyramid(images)] for i in range(2)]
    for view in VIEWS:
        new = box_views(view, None, index, boxes, cameras, size=8, pyramids=pyramids)
        old = bench.box_views_replaced(view, images, index, boxes, cameras, size=8)
        assert torch.equal(new, old), view


VIEW_PARAMS = {"crop_size": 16, "margin": 1.5, "spherical_map": "stretched", "spherical_readout": "roll"}
ARMS_OF = {"planar": ("planar", "rays"), "rays_only": ("none", "rays")}


def test_an_arm_module_is_its_arms_view_and_box_input_with_the_notebooks_settings():
    from thesislib.traffic.views.modules import ARMS, arm_module

    model = arm_module("spherical", VIEW_PARAMS, (96, 64))
    assert (model.view, model.box_input, model.crop_size) == ("spherical", "rays", 16)
    assert model.margin == 1.5 and model.spherical_map == "stretched" and model.d_pixels.readout == "roll"
    assert model.box_scale.tolist() == [96.0, 64.0, 96.0, 64.0]
    for arm, (view, box_input) in ARMS.items():
        built = arm_module(arm, VIEW_PARAMS, (96, 64))
        assert (built.view, built.box_input) == (view, box_input)
    with pytest.raises(KeyError):
        arm_module("fisheye", VIEW_PARAMS, (96, 64))


def test_each_run_is_scored_by_its_arms_module_with_its_weights(monkeypatch):
    from thesislib.traffic.views import report
    from thesislib.traffic.views.modules import arm_module

    torch.manual_seed(0)
    planned = [(("planar", "seen", 0), None), (("rays_only", "all", 0), None)]
    results = [{"state": arm_module(label[0], VIEW_PARAMS, (96, 64)).state_dict(), "history": {"run": k}}
               for k, (label, _) in enumerate(planned)]
    calls = []

    def fake_evaluate(model, data, k_noise, seed):  # three pairs in two frames, made-up errors
        calls.append((model, k_noise, seed))
        error = np.array([1.0, 2.0, 4.0])
        return {"frame": np.array([0, 0, 1]), "err_d": error, "err_a": error, "err_b": error,
                "pair_ids": np.arange(3), "mae_d": error.mean(), "mae_a": 1.0, "mae_b": 3.0}

    monkeypatch.setattr(report, "evaluate", fake_evaluate)
    tests = {"seen": type("Data", (), {"n_frames": 2})()}
    scored = report.score_runs(planned, results, tests, {**VIEW_PARAMS, "k_noise": 0.2, "seed": 4}, (96, 64), "cpu")
    assert list(scored) == [label for label, _ in planned] and [c[1:] for c in calls] == [(0.2, 21)] * 2
    for (model, _, _), (label, _), result in zip(calls, planned, results):
        assert (model.view, model.box_input) == ARMS_OF[label[0]] and model.crop_size == 16
        assert all(torch.equal(v, result["state"][k]) for k, v in model.state_dict().items())
    assert scored[("rays_only", "all", 0)]["history"] == {"run": 1}
    entry = scored[("planar", "seen", 0)]
    assert entry["mae_m"]["seen"] == pytest.approx(7 / 3) and entry["position_mae_m"]["seen"] == 2.0
    assert entry["per_frame"]["seen"].tolist() == [1.5, 4.0]


def test_full_sizing_stores_never_when_only_more_frames_would_decide():
    """An item-dominated comparison: no number of runs brings the half-width below δ/2 (stats.NEVER),
    stored as "never" (JSON holds no infinity) and worded so, also when read back from a file."""
    import json

    from thesislib.stats import Comparison
    from thesislib.traffic.views.report import full_sizing, sizing_text

    c = Comparison(0.05, -0.25, 0.35, 5, 40, "inconclusive", "jackknife", 0.95, 0.1, None, 4.0,
                   run_variance=1e-4, item_variance=0.02, interaction_variance=1e-4)
    sizing = json.loads(json.dumps(full_sizing(c, runs=10, test_frames=100, test_frames_here=100)))
    assert sizing["runs_to_decide"] == "never"
    assert "deciding every outcome no number of runs (only more test frames would)" in sizing_text(sizing)
