"""Notebook 07's views of a box, camera poses and distance modules, against hand-made cases."""

import numpy as np
import pytest
import torch

from thesislib.camera import WideAngleCamera
from thesislib.traffic.poses import PoseRanges, camera_from_vector, pose_vector
from thesislib.traffic.view_distance import ViewDistanceModule, pixel_branch_parameters
from thesislib.traffic.views import box_rays, box_views, cap_directions, normalised_directions, view_frames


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


def test_a_bright_dot_at_the_ray_lands_at_the_caps_pole():
    camera = WideAngleCamera(yaw_deg=30.0)
    direction = camera.ray(500.0, 120.0)
    dot = lambda d: np.exp(-np.sum((d - direction) ** 2, axis=-1) / (2 * np.radians(0.6) ** 2))
    image = _render(camera, dot)
    box = torch.as_tensor(_box_of(camera, direction, 3.0), dtype=torch.float32)
    cap = box_views("spherical", image, [0], box, [camera], size=16)[0, 0]  # (polar angle, azimuth)
    rows = cap.mean(1)
    assert int(rows.argmax()) == 0 and rows[0] > 5 * rows[4:].max()
    frames, radius = view_frames(camera, box.numpy())
    first_ring = cap_directions(frames, radius, 8)[0, 0]
    angles = np.arccos(np.clip(first_ring @ frames[0, 0], -1, 1))  # from the box's centre ray
    assert np.allclose(angles, radius[0] / 32, atol=1e-9)  # beta_0 = pi / (4b) of pi, scaled to the cap


def test_turning_the_camera_about_its_centre_leaves_the_turned_views_of_a_ray():
    """Two cameras at one place, turned apart, and a box centred on the same ray in each: the view
    frames agree, and at one radius the normalised and spherical views agree up to resampling,
    while the planar crops do not. (How the 2D box of a real object changes as the camera turns,
    and with it the radius, is outside this test.)"""
    from thesislib.traffic.views import _sample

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
            "normalised": _sample(image, [0], normalised_directions(frames_of[name], radius, 16), [camera], image.shape[-2:])[0],
            "spherical": _sample(image, [0], cap_directions(frames_of[name], radius, 8), [camera], image.shape[-2:])[0],
            "planar": box_views("planar", image, [0], torch.as_tensor(box, dtype=torch.float32), [camera], size=16)[0]}
    assert np.allclose(frames_of["a"], frames_of["b"], atol=1e-9)
    gap = {v: float((views["a"][v] - views["b"][v]).abs().mean()) for v in views["a"]}
    spread = float(views["a"]["normalised"].std())
    assert gap["normalised"] < 0.1 * spread and gap["spherical"] < 0.1 * spread
    assert gap["planar"] > 3 * max(gap["normalised"], gap["spherical"])


def test_pose_sets_are_disjoint_and_within_their_ranges():
    ranges = PoseRanges()
    for pose_set, other in (("seen", "unseen"), ("unseen", "seen")):
        cameras = [ranges.camera(s, pose_set) for s in range(200)]
        assert all(ranges.contains(c, pose_set) and not ranges.contains(c, other) for c in cameras)
        assert all(6 <= c.height_m <= 15 and 30 <= c.pitch_deg <= 60 and 0 <= c.yaw_deg < 360 for c in cameras)
        nearest = [np.linalg.norm(ranges.corners() - c.position[:2], axis=1).min() for c in cameras]
        assert max(nearest) <= ranges.pole_offset_m + 1e-9  # every pole stands near a corner of the crossing
    camera = ranges.camera(3, "seen")
    assert np.allclose(pose_vector(ranges.camera(3, "seen")), pose_vector(camera))  # the same seed, the same camera
    assert np.allclose(pose_vector(camera_from_vector(pose_vector(camera))), pose_vector(camera))
    assert np.allclose(camera_from_vector(pose_vector(camera)).rotation, camera.rotation)


@pytest.mark.parametrize("make, match", [
    (lambda: PoseRanges(height_m=(15.0, 6.0)), "height_m must have low < high"),
    (lambda: PoseRanges(pitch_deg=(30.0, 95.0)), r"pitch_deg\[1\] must be a number in \[5, 85\]"),
    (lambda: PoseRanges(pole_offset_m=-1.0), "pole_offset_m must be"),
    (lambda: PoseRanges().camera(0, "familiar"), "pose_set must be one of seen, unseen"),
    (lambda: ViewDistanceModule("fisheye"), "view must be one of planar, normalised, spherical"),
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


def test_a_module_trains_on_frames_with_poses(tmp_path):
    from thesislib.traffic import VehiclePairs, generate_dataset
    from thesislib.traffic.dataset import dataset_folder
    from thesislib.traffic.distance import TrainConfig, evaluate, train
    from thesislib.traffic.scene import intersection_camera

    ranges = PoseRanges()
    folder = generate_dataset(tmp_path, n_frames=8, seed=5, workers=1, poses=(ranges, "unseen"), progress=False)
    keys = {dataset_folder(tmp_path, 5, intersection_camera(), 30.0, p).name for p in
            (None, (ranges, "seen"), (ranges, "unseen"), (PoseRanges(pole_offset_m=1.0), "unseen"))}
    assert len(keys) == 4 and folder.name in keys
    data = VehiclePairs(folder)
    assert len(data.cameras) == 8 and all(ranges.contains(c, "unseen") for c in data.cameras)
    assert len({round(c.yaw_deg, 6) for c in data.cameras}) == 8
    for view in ("normalised", "spherical"):
        torch.manual_seed(0)
        model = ViewDistanceModule(view)
        model.fit_targets(data)
        history = train(model, data, data, TrainConfig(epochs=2, restart_epochs=2), seed=0)
        assert history["total_epochs"] == 2 and np.isfinite(history["best_val_mae_m"])
        again = evaluate(model, data, 0.2, seed=3)
        assert np.array_equal(again["err_d"], evaluate(model, data, 0.2, seed=3)["err_d"])


def test_the_view_modules_are_distance_modules_built_by_their_parent():
    """ViewDistanceModule runs DistanceModule's constructor (it once skipped it and rebuilt the
    layers by hand): the parent's attributes are there, and a seed gives the same weights, in the
    same order, as building the box branch, then the view's pixel branch, then the head by hand."""
    import torch
    from torch import nn

    from thesislib.traffic.distance import DistanceModule
    from thesislib.traffic.view_distance import SphericalBranch, ViewDistanceModule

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
