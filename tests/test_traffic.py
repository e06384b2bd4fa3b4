"""Simulated intersections and the thesis's box noise (Chapter 4, groundwork for notebook 06)."""

import numpy as np
import pytest

from thesislib.traffic import corner_box, noisy_boxes, simulate_frame, simulate_sequence


@pytest.fixture(scope="module")
def frame():
    return simulate_frame(3)


def test_noise_zero_leaves_boxes_unchanged():
    boxes = np.array([[10, 20, 50, 40], [0, 0, 5, 5]], float)
    assert np.array_equal(noisy_boxes(boxes, 0.0, np.random.default_rng(0)), boxes)


@pytest.mark.parametrize("same_offset", [False, True])
def test_noise_bounds_and_zero_mean(same_offset):
    rng = np.random.default_rng(1)
    box = np.array([100.0, 50.0, 140.0, 70.0])  # 40 wide, 20 high
    k = 0.2
    out = noisy_boxes(np.tile(box, (200_000, 1)), k, rng, same_offset=same_offset)
    shift = out - box
    limit = k * np.array([40, 20, 40, 20])
    assert np.all(np.abs(shift) <= limit + 1e-9)
    assert np.allclose(shift.mean(0), 0, atol=0.01 * limit.max())
    if same_offset:  # one draw for both corners: a pure translation
        assert np.allclose(out[:, 2] - out[:, 0], 40) and np.allclose(out[:, 3] - out[:, 1], 20)
    else:
        assert np.std(out[:, 2] - out[:, 0]) > 1.0


def test_noise_rejects_bad_input():
    with pytest.raises(ValueError, match="k_noise"):
        noisy_boxes([[0, 0, 1, 1]], -0.1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="shape"):
        noisy_boxes([[0, 0, 1]], 0.1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="x2 >= x1"):
        noisy_boxes([[5, 0, 1, 1]], 0.1, np.random.default_rng(0))


def test_noisy_boxes_stay_valid_at_large_noise():
    out = noisy_boxes(np.array([[0, 0, 10, 10]] * 1000, float), 0.8, np.random.default_rng(2))
    assert np.all(out[:, 2] >= out[:, 0]) and np.all(out[:, 3] >= out[:, 1])


def test_corner_box():
    assert corner_box(np.array([[1, 5], [3, 2], [2, 9]])).tolist() == [1, 2, 3, 9]


def test_same_seed_same_frame(frame):
    again = simulate_frame(3)
    assert np.array_equal(frame.rgb, again.rgb)
    assert [v["kind"] for v in frame.vehicles] == [v["kind"] for v in again.vehicles]
    assert all(np.array_equal(a["corners3d"], b["corners3d"]) for a, b in zip(frame.vehicles, again.vehicles))
    assert not np.array_equal(frame.rgb, simulate_frame(4).rgb)


def test_skipping_the_visible_fraction_changes_nothing_else(frame):
    """Without the renders of each vehicle alone, the frame is the same and the fraction is NaN."""
    quick = simulate_frame(3, visible_fraction=False)
    assert np.array_equal(frame.rgb, quick.rgb) and np.array_equal(frame.segmentation, quick.segmentation)
    for a, b in zip(frame.vehicles, quick.vehicles):
        assert np.isnan(b["visible_fraction"]) and a["visible_pixels"] == b["visible_pixels"]
        assert a["detected"] == b["detected"] and np.array_equal(a["corners3d"], b["corners3d"])
        same_box = a["box_corners"] is None and b["box_corners"] is None
        assert same_box or np.array_equal(a["box_corners"], b["box_corners"])


def test_ground_truth_fields(frame):
    assert frame.rgb.shape == (360, 640, 3) and frame.rgb.dtype == np.uint8
    assert frame.detected, "a default frame has vehicles within 30 m"
    for v in frame.vehicles:
        assert v["corners3d"].shape == (8, 3)
        assert np.allclose(v["centroid"], v["corners3d"].mean(0))
        assert v["kind"] in ("car", "van", "bus", "truck", "motorcycle")
        assert 0.0 <= v["visible_fraction"] <= 1.0
        assert v["detected"] == (v["distance_m"] <= 30.0 and v["visible_pixels"] > 0)
        assert (v["box_mask"] is None) == (v["visible_pixels"] == 0)


def test_corner_box_contains_mask_box(frame):
    checked = 0
    for v in frame.vehicles:
        if v["box_mask"] is None or v["box_corners"] is None:
            continue
        bm, bc = v["box_mask"], v["box_corners"]
        assert bc[0] <= bm[0] + 1 and bc[1] <= bm[1] + 1 and bc[2] >= bm[2] - 1 and bc[3] >= bm[3] - 1
        checked += 1
    assert checked >= 3


def test_projection_agrees_with_the_renderer(frame):
    """The projected centre of a vehicle's roof lands on that vehicle's pixels."""
    checked = 0
    for k, v in enumerate(frame.vehicles):
        if v["visible_fraction"] < 0.999 or v["visible_pixels"] < 50:
            continue
        roof = v["centroid"] + [0, 0, v["size"][2] / 2 - 0.05]
        u, row = frame.camera.project(roof)
        if not (0 <= u < frame.camera.width and 0 <= row < frame.camera.height):
            continue
        assert frame.segmentation[int(row), int(u)] == k
        checked += 1
    assert checked >= 3


def test_vehicles_move_along_their_lanes():
    first, second = simulate_sequence(5, n_frames=2, dt_s=0.5)
    for a, b in zip(first.vehicles, second.vehicles):
        step = b["centroid"] - a["centroid"]
        assert np.linalg.norm(step) == pytest.approx(0.5 * a["speed_mps"])
        heading = np.array([np.cos(a["yaw"]), np.sin(a["yaw"]), 0.0])
        assert np.allclose(step, 0.5 * a["speed_mps"] * heading)


@pytest.mark.parametrize("kwargs, match", [
    (dict(seed=-1), "seed"), (dict(n_frames=0), "n_frames"), (dict(n_vehicles=-2), "n_vehicles"),
    (dict(max_distance_m=0), "max_distance_m"), (dict(dt_s=-1.0), "dt_s"), (dict(close_pair_rate=2.0), "close_pair_rate"),
])
def test_bad_parameters(kwargs, match):
    args = dict(seed=0, n_frames=1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate_sequence(**args)


def test_pair_dataset_is_deterministic_atomic_and_resumable(tmp_path, monkeypatch):
    from thesislib.traffic import VehiclePairs, crop_boxes, generate_dataset
    from thesislib.traffic.sim import frames as dataset_module

    folder = generate_dataset(tmp_path, n_frames=16, seed=2, workers=2, progress=False)
    pairs = VehiclePairs(folder)
    assert len(pairs) > 0
    item = pairs[0]
    assert item["box_corners"].shape == (2, 4) and item["distance_m"] > 0
    frame = simulate_frame(int(pairs.seeds[item["frame"]]))
    detected = [v for v in frame.detected if v["box_mask"] is not None and v["box_corners"] is not None]
    assert any(np.allclose(v["centroid"], item["centroid"][0]) for v in detected)
    images = pairs.float_images([item["frame"]])
    assert np.array_equal(images[0].permute(1, 2, 0).mul(255).round().byte().numpy(), frame.rgb)
    crops = crop_boxes(images, [0, 0], item["box_corners"], size=24)
    assert crops.shape == (2, 3, 24, 24)
    # frames group their vehicles and pairs; distances agree with the pairs' items
    assert sum(len(p) for p in pairs.frame_pairs) == len(pairs)
    for f, ids in enumerate(pairs.frame_pairs):
        assert np.all(pairs.vehicles["frame"][pairs.pairs[ids]] == f)
    assert np.all(pairs.closest_m <= pairs.distance_m) and np.all(pairs.closest_m >= 0)

    shard = folder / "shard-00001.npz"
    before = (folder / "shard-00000.npz").stat().st_mtime_ns
    shard.unlink()
    calls = []
    real = dataset_module._make_shard
    monkeypatch.setattr(dataset_module, "_make_shard", lambda job: calls.append(job[1]) or real(job))
    generate_dataset(tmp_path, n_frames=16, seed=2, workers=1, progress=False)
    assert calls == [1] and (folder / "shard-00000.npz").stat().st_mtime_ns == before
    assert len(VehiclePairs(folder)) == len(pairs)
    assert dataset_module.dataset_folder(tmp_path, 3, frame.camera, 30.0) != folder
    # a truncated shard is named by the reader and remade by the generator
    whole = shard.read_bytes()
    shard.write_bytes(whole[: len(whole) // 3])
    with pytest.raises(ValueError, match=r"shard-00001.npz is missing, unrecorded or damaged.*notebook 06"):
        VehiclePairs(folder)
    generate_dataset(tmp_path, n_frames=16, seed=2, workers=1, progress=False)
    assert shard.read_bytes() == whole
    with pytest.raises(ValueError, match="n_frames"):
        generate_dataset(tmp_path, n_frames=-1)
