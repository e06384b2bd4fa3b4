"""The distance module D_d, its no-pixel ablation, their training and the closest box distance (Section 4.5)."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from thesislib.camera import WideAngleCamera, box_corners
from thesislib.results import atomic_write_npz
from thesislib.shards import record_shard
from thesislib.traffic import VehiclePairs
from thesislib.traffic.dataset import FRAMES_PER_SHARD
from thesislib.traffic.distance import (DistanceModule, TrainConfig, count_parameters, evaluate, frame_batch,
                                        frame_errors, noise_sweep, off_axis_angle_deg, thesis_schedule, train_control,
                                        train_no_pixel, train_with_pixels)
from thesislib.traffic.sim.separation import closest_distances

W, H = 96, 64


def fake_dataset(folder, per_frame=(3, 2, 4, 3, 1, 3, 2, 3), seed=0):
    """One shard of made-up frames without running the simulator: random images and boxes, and
    positions on the ground that depend smoothly on the box (as a camera's would)."""
    rng = np.random.default_rng(seed)
    assert len(per_frame) == FRAMES_PER_SHARD
    frame = np.repeat(np.arange(FRAMES_PER_SHARD), per_frame)
    n = len(frame)
    xy = rng.uniform(0, W - 20, (n, 2)) * [1, (H - 20) / (W - 20)]
    box = np.c_[xy, xy + rng.uniform(6, 20, (n, 2))].astype(np.float32)
    centre = (box[:, :2] + box[:, 2:]) / 2
    centroid = np.c_[40 * centre[:, 0] / W - 20, 30 * (1 - centre[:, 1] / H) + 0.3 * (box[:, 2] - box[:, 0]), np.full(n, 0.8)]
    size = np.tile([4.5, 1.8, 1.6], (n, 1))
    yaw = rng.uniform(0, np.pi, n)
    arrays = {"rgb": rng.integers(0, 256, (FRAMES_PER_SHARD, H, W, 3), dtype=np.uint8),
              "seeds": np.arange(FRAMES_PER_SHARD), "frame": frame,
              "corners3d": np.stack([box_corners(c, s, y) for c, s, y in zip(centroid, size, yaw)]),
              "centroid": centroid, "box_corners": box, "box_mask": box + [1, 1, -1, -1], "kind": np.zeros(n, np.int64),
              "yaw": yaw, "size": size, "visible_fraction": np.ones(n)}
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_npz(folder / "shard-00000.npz", arrays)
    record_shard(folder / "shard-00000.npz")
    return VehiclePairs(folder)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return fake_dataset(tmp_path_factory.mktemp("fake"))


def test_pairs_and_distances(data):
    assert len(data) == sum(k * (k - 1) // 2 for k in (3, 2, 4, 3, 1, 3, 2, 3))
    a, b = data.pairs.T
    assert np.allclose(data.distance_m, np.linalg.norm(data.vehicles["centroid"][a] - data.vehicles["centroid"][b], axis=1))
    assert len(data.frame_pairs[4]) == 0


def test_frame_batch_indexes_the_right_vehicles(data):
    rng = np.random.default_rng(0)
    images, index, boxes, pairs, targets = frame_batch(data, [2, 5], 0.0, rng)
    assert images.shape == (2, 3, H, W) and len(boxes) == 7 and len(pairs) == 6 + 3
    assert torch.equal(torch.as_tensor(data.vehicles["box_corners"][np.r_[data.frame_vehicles[2], data.frame_vehicles[5]]]),
                       boxes)
    assert set(index.tolist()) == {0, 1}
    # pairs never mix frames, and the targets are the pairs' own
    assert torch.all(index[pairs[:, 0]] == index[pairs[:, 1]])
    assert np.allclose(targets["d"].numpy(), data.distance_m[targets["pair_ids"]])
    assert np.allclose((targets["p_b"] - targets["p_a"]).norm(dim=1).numpy(), targets["d"].numpy(), atol=1e-5)
    _, _, _, swapped, t2 = frame_batch(data, [2, 5], 0.0, np.random.default_rng(1), swap=True)
    assert np.allclose(t2["d"].numpy(), targets["d"].numpy())  # the distance does not depend on the order
    assert frame_batch(data, [2], 0.0, rng, images=False)[0] is None


def test_module_shapes_and_what_it_looks_at(data):
    rng = np.random.default_rng(0)
    images, index, boxes, pairs, _ = frame_batch(data, [0, 2], 0.0, rng)
    torch.manual_seed(0)
    with_pixels = DistanceModule(use_pixels=True, image_size=(W, H), crop_size=16, width=8).eval()
    no_pixel = DistanceModule(use_pixels=False, image_size=(W, H), crop_size=16, width=8).eval()
    no_pixel.load_state_dict(with_pixels.state_dict())  # the same parameters
    p_a, p_b, d = with_pixels(images, index, boxes, pairs)
    assert p_a.shape == p_b.shape == (len(pairs), 3) and d.shape == (len(pairs),)
    other = torch.rand_like(images)
    assert not torch.allclose(with_pixels(other, index, boxes, pairs)[2], d)
    assert torch.equal(no_pixel(other, index, boxes, pairs)[2], no_pixel(images, index, boxes, pairs)[2])
    assert count_parameters(no_pixel) < count_parameters(with_pixels) == count_parameters(no_pixel, used_only=False)
    # gradients reach every used parameter
    with_pixels.train()
    sum(x.sum() for x in with_pixels(images, index, boxes, pairs)).backward()
    assert all(p.grad is not None and torch.isfinite(p.grad).all() for p in with_pixels.parameters())


@pytest.mark.parametrize("kwargs, match", [
    (dict(epochs=0), "epochs"), (dict(lr=0.0), "lr"), (dict(k_noise=-0.1), "k_noise"), (dict(box_kind="oval"), "box_kind"),
    (dict(target="bumper"), "target"), (dict(frames_per_batch=1.5), "frames_per_batch"), (dict(weight_decay=float("nan")), "weight_decay"),
])
def test_bad_training_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrainConfig(**kwargs)


def test_bad_module_parameters(data):
    with pytest.raises(ValueError, match="crop_size"):
        DistanceModule(crop_size=3)
    with pytest.raises(ValueError, match="boxes_from"):
        train_with_pixels(data, data, TrainConfig(epochs=1), DistanceModule(use_pixels=True))


def test_evaluation_is_deterministic(data):
    model = DistanceModule(use_pixels=True, image_size=(W, H), crop_size=16, width=8)
    first, second = evaluate(model, data, 0.2, seed=3), evaluate(model, data, 0.2, seed=3)
    assert np.array_equal(first["err_d"], second["err_d"]) and len(first["err_d"]) == len(data)
    assert not np.array_equal(first["boxes"], evaluate(model, data, 0.2, seed=4)["boxes"])


def test_noise_sweep_draws_the_noise_as_in_training(data):
    """With ``same_offset`` every level is evaluated with one draw shared by both corners, as the
    models trained with ``noise_draws="shared"`` saw it (the sweep ignored it before)."""
    model = DistanceModule(use_pixels=False, image_size=(W, H), width=8)
    for shared in (False, True):
        sweep = noise_sweep([model], data, [0.0, 0.3], seed=5, same_offset=shared)
        direct = [evaluate(model, data, k, seed=5 + i, same_offset=shared)["mae_d"] for i, k in enumerate([0.0, 0.3])]
        assert sweep["per_model"][0] == pytest.approx(direct)
        assert sweep["per_frame"].shape == (1, 2, len(sweep["frame_pairs"]))
    independent = noise_sweep([model], data, [0.3], seed=5)["per_model"][0][0]
    assert independent != pytest.approx(noise_sweep([model], data, [0.3], seed=5, same_offset=True)["per_model"][0][0])


def test_frame_errors_are_weighted_groups_of_pairs(data):
    result = evaluate(DistanceModule(use_pixels=False, image_size=(W, H), width=8), data, 0.2, seed=1)
    means, counts = frame_errors(result, data.n_frames)
    assert counts.sum() == len(data) and np.all(counts > 0)  # frame 4 has one vehicle: no pair, left out
    assert len(means) == sum(len(p) > 0 for p in data.frame_pairs)
    assert np.sum(means * counts) / counts.sum() == pytest.approx(result["mae_d"])


def test_schedule_seeds_the_validation_noise_from_the_notebook():
    """The validation noise followed seed 12345 whatever the notebook's seed; now its own seed."""
    a, b = thesis_schedule(120, 20, 3, 0.2, False, eval_seed=0), thesis_schedule(120, 20, 3, 0.2, False, eval_seed=1)
    assert a[0].eval_seed == a[1].eval_seed == 0 and b[0].eval_seed == b[1].eval_seed == 1
    assert a[1].freeze_boxes and not a[0].freeze_boxes and a[0].restart_epochs == 40 and a[1].restart_epochs == 6


def test_control_arm_trains_the_head_only_without_pixels(data):
    """The control arm gets D_d's second stage without pixels: box layers as the no-pixel run left
    them, the pixel branch unused, the head trained on, the same number of epochs."""
    config = TrainConfig(epochs=20, frames_per_batch=8, lr=1e-2, k_noise=0.0, restart_epochs=20, weight_decay=0.0)
    no_pixel, _ = train_no_pixel(data, data, config, seed=0, width=16)
    second = TrainConfig(epochs=5, frames_per_batch=4, lr=1e-3, k_noise=0.0, restart_epochs=5, freeze_boxes=True)
    control, history = train_control(data, data, second, no_pixel, seed=0)
    assert not control.use_pixels and control is not no_pixel and len(history["lr"]) == 5
    for name, value in no_pixel.state_dict().items():
        same = torch.equal(value, control.state_dict()[name])
        if name.startswith(("d_bbox.", "d_pixels.")) or not value.is_floating_point() or value.dim() == 0:
            assert same, name  # frozen, unused, or buffers
        elif name.startswith("d_head.") and name.endswith("weight"):
            assert not same, name
    with pytest.raises(ValueError, match="boxes_from"):
        train_control(data, data, second, control.__class__(use_pixels=True), seed=0)


def test_both_models_overfit_a_handful_of_pairs(data):
    """Without box noise, on the pairs it trains on, each module must drive its errors far below
    the spread of the targets (the mean distance between the vehicles is about 20 m)."""
    config = TrainConfig(epochs=300, frames_per_batch=8, lr=1e-2, k_noise=0.0, restart_epochs=300, weight_decay=0.0)
    no_pixel, history = train_no_pixel(data, data, config, seed=0, crop_size=16, width=32)
    assert history["val"]["err_d"][0] > 3.0  # where it starts
    assert history["best_val_mae_m"] < 0.5 and history["val"]["err_a"][-1] < 1.0
    frozen = {k: v.clone() for k, v in no_pixel.d_bbox.state_dict().items()}
    pixels_config = TrainConfig(epochs=80, frames_per_batch=8, lr=2e-3, k_noise=0.0, restart_epochs=80,
                                weight_decay=0.0, freeze_boxes=True)
    with_pixels, h2 = train_with_pixels(data, data, pixels_config, no_pixel, seed=0)
    assert h2["best_val_mae_m"] < 0.5 and h2["best_epoch"] >= 1 and len(h2["lr"]) == 80
    assert all(torch.equal(v, with_pixels.d_bbox.state_dict()[k]) for k, v in frozen.items())  # box layers kept
    assert not any(p.requires_grad is False for p in with_pixels.parameters())  # unfrozen after training
    lr = np.array(h2["lr"])
    assert lr[0] == pytest.approx(2e-3) and lr.min() < 1e-4  # one cosine period over the run


def test_closest_distances_known_cases():
    centres = np.array([[0, 0, 0.75], [6, 0, 0.75], [0, 5, 0.75], [3, 3, 1.0], [1, 0.5, 0.75]])
    sizes = np.array([[4, 2, 1.5]] * 3 + [[2, 2, 2], [4, 2, 1.5]])
    yaws = np.array([0, 0, np.pi / 2, np.pi / 4, 0.3])
    d = closest_distances(centres, sizes, yaws, [(0, 1), (0, 2), (0, 3), (0, 4)])
    # box 0 spans x in [-2, 2], y in [-1, 1]; box 3 is a 2 m square turned 45 degrees about (3, 3),
    # whose near edge lies on x + y = 6 - sqrt(2): its distance to box 0's corner (2, 1)
    expected_3 = (6 - np.sqrt(2) - 3) / np.sqrt(2)
    assert d[:2] == pytest.approx([2.0, 2.0], abs=1e-3)
    assert d[2] == pytest.approx(expected_3, abs=1e-3)
    assert d[3] == 0.0  # overlapping boxes touch
    with pytest.raises(ValueError, match="sizes"):
        closest_distances(centres, -sizes, yaws, [(0, 1)])
    with pytest.raises(ValueError, match="pairs"):
        closest_distances(centres, sizes, yaws, [(0, 9)])


def _brute_force_distance(ca, sa, ya, cb, sb, yb, n=80):
    """Smallest distance between points sampled densely on the two boxes' surfaces, or 0 when a
    corner of one box lies inside the other (convex solids that overlap)."""
    def surface(c, s, y):
        g = np.linspace(-0.5, 0.5, n)
        u, v = np.meshgrid(g, g)
        faces = []
        for axis in range(3):
            for sign in (-0.5, 0.5):
                p = np.zeros((n * n, 3))
                others = [k for k in range(3) if k != axis]
                p[:, axis] = sign
                p[:, others[0]], p[:, others[1]] = u.ravel(), v.ravel()
                faces.append(p * s)
        p = np.concatenate(faces)
        r = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
        return p @ r.T + c

    def inside(points, c, s, y):
        r = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
        return np.any(np.all(np.abs((points - c) @ r) <= s / 2, axis=1))

    if inside(box_corners(ca, sa, ya), cb, sb, yb) or inside(box_corners(cb, sb, yb), ca, sa, ya):
        return 0.0
    return float(cKDTree(surface(cb, sb, yb)).query(surface(ca, sa, ya))[0].min())


@settings(max_examples=25, deadline=None)
@given(st.floats(-12, 12), st.floats(-12, 12), st.floats(0, np.pi), st.floats(0, np.pi), st.floats(0, 1.5))
def test_closest_distance_against_brute_force(dx, dy, ya, yb, dz):
    ca, cb = np.array([0, 0, 0.8]), np.array([dx, dy, 0.8 + dz])
    sa, sb = np.array([4.5, 1.8, 1.6]), np.array([9.0, 2.5, 3.2])
    got = closest_distances(np.stack([ca, cb]), np.stack([sa, sb]), np.array([ya, yb]), [(0, 1)])[0]
    want = _brute_force_distance(ca, sa, ya, cb, sb, yb)
    if want < 0.2:  # sampled surfaces of overlapping boxes: only "touching" is checked
        assert got < 0.25
    else:
        assert got == pytest.approx(want, abs=0.1)  # the samples are at most 0.12 m apart


def test_off_axis_angle():
    camera = WideAngleCamera()
    cu, cv = camera.centre
    centre = [cu - 5, cv - 5, cu + 5, cv + 5]
    edge = [camera.width - 2, cv - 1, camera.width, cv + 1]
    angles = off_axis_angle_deg(camera, np.array([centre, edge]))
    assert angles[0] == pytest.approx(0.0, abs=1e-9)
    assert angles[1] == pytest.approx(camera.hfov_deg / 2, abs=0.2)


@pytest.mark.parametrize("device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(
    not torch.cuda.is_available(), reason="no CUDA device"))])
def test_the_distance_modules_train_and_evaluate_on_the_given_device(data, device):
    config = TrainConfig(epochs=1, frames_per_batch=4, lr=1e-3, k_noise=0.2, restart_epochs=1)
    no_pixel, _ = train_no_pixel(data, data, config, seed=0, width=16, device=device)
    assert next(no_pixel.parameters()).device.type == device
    with_pixels, _ = train_with_pixels(data, data, config, no_pixel, seed=0)
    assert next(with_pixels.parameters()).device.type == device
    result = evaluate(with_pixels, data, k_noise=0.2, seed=0)
    assert isinstance(result["err_d"], np.ndarray) and np.isfinite(result["mae_d"])


def test_training_killed_inside_a_job_continues_at_its_next_epoch_with_the_same_numbers(data, tmp_path,
                                                                                       monkeypatch):
    """The job's training state is kept after every epoch (here: at once); a run killed during an
    epoch's validation, started again in the same job, gives the weights and history of a run never
    stopped."""
    from thesislib import jobs
    from thesislib.traffic.distance import training as distance  # the module whose train() reads them

    config = TrainConfig(epochs=4, frames_per_batch=8, lr=1e-2, k_noise=0.1, restart_epochs=2, weight_decay=0.0)
    whole, reference = train_no_pixel(data, data, config, seed=0, width=16)
    monkeypatch.setattr(distance, "RESUME_EVERY_S", 0.0)
    monkeypatch.setattr(jobs, "_CURRENT", tmp_path / "distance_run-x")
    evaluate, calls = distance.evaluate, []

    def dies_at_the_third(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt  # a kill during epoch 3's validation
        return evaluate(*args, **kwargs)

    monkeypatch.setattr(distance, "evaluate", dies_at_the_third)
    with pytest.raises(KeyboardInterrupt):
        train_no_pixel(data, data, config, seed=0, width=16)
    assert list(tmp_path.glob(".distance_run-x.distance-*.resume.pt"))
    again, history = train_no_pixel(data, data, config, seed=0, width=16)
    assert len(calls) == 3 + 2  # epochs 3 and 4 only
    assert history["val"] == reference["val"] and history["lr"] == reference["lr"]
    assert history["best_epoch"] == reference["best_epoch"]
    for name, value in whole.state_dict().items():
        assert torch.equal(value, again.state_dict()[name]), name


def test_trained_runs_rebuild_each_module_from_its_weights_with_its_history():
    from thesislib.traffic.distance.runs import trained_runs

    torch.manual_seed(0)
    saved = [DistanceModule(use_pixels=True, image_size=(W, H), crop_size=16) for _ in range(2)]
    outputs = [{"state": m.state_dict(), "history": {"best_epoch": k}} for k, m in enumerate(saved)]
    runs = trained_runs(outputs, (W, H), 16, "cpu", with_pixels=True)
    assert [h for _, h in runs] == [{"best_epoch": 0}, {"best_epoch": 1}]
    for (model, _), original in zip(runs, saved):
        assert model.use_pixels and model.crop_size == 16 and model is not original
        assert all(torch.equal(v, original.state_dict()[k]) for k, v in model.state_dict().items())
    no_pixel = trained_runs(outputs[:1], (W, H), 16, "cpu")
    assert len(no_pixel) == 1 and not no_pixel[0][0].use_pixels
