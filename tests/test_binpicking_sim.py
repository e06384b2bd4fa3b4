"""Simulated bins: determinism, masks and boxes, labels on hand-built scenes, data sets."""

import json
import os

import numpy as np
import pybullet as pb
import pytest

from thesislib.binpicking import BinSceneDataset, SceneConfig, generate_dataset, simulate_scene
from thesislib.binpicking.sim import dataset as dataset_module
from thesislib.binpicking.sim.objects import box_body
from thesislib.binpicking.sim.scenes import lift_label, new_client, render_and_label

TOP_DOWN = {"eye": [0.0, 0.0, 0.9], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov_deg": 40.0,
            "light_direction": [0.3, 0.2, 1.0], "light_color": [1, 1, 1], "ambient": 0.6, "diffuse": 0.5,
            "specular": 0.1}
SMALL = SceneConfig(family="bin", image_size=64, min_objects=2, max_objects=4, settle_steps=120)


@pytest.fixture(scope="module")
def scene():
    return simulate_scene(11, n_objects=10)


def test_same_seed_same_scene_byte_for_byte_and_its_depth_to_a_micrometre(scene):
    again = simulate_scene(11, n_objects=10)
    for key in ("rgb", "visible_masks", "amodal_masks", "boxes", "edges", "occlusion_pixels"):
        assert np.array_equal(getattr(scene, key), getattr(again, key)), key
    # PyBullet's TinyRenderer can change the depth buffer's last bits between two calls in one
    # process (seen once in eight repeated generations, by 1.8e-6 m at most; tests/test_workers.py)
    assert np.array_equal(np.isinf(scene.depth), np.isinf(again.depth))
    finite = np.isfinite(scene.depth)
    assert np.abs(scene.depth[finite] - again.depth[finite]).max() <= 1e-5
    assert scene.tags == again.tags
    other = simulate_scene(12, n_objects=10)
    assert not np.array_equal(scene.rgb, other.rgb)


def test_shapes_and_types(scene):
    n, h = scene.n, scene.rgb.shape[0]
    assert scene.rgb.shape == (h, h, 3) and scene.rgb.dtype == np.uint8
    assert scene.depth.dtype == np.float32 and scene.visible_masks.shape == (n, h, h)
    assert scene.boxes.shape == (n, 4) and scene.boxes.dtype == np.float32
    assert scene.edges.dtype == np.int64 and scene.occlusion_pixels.shape == (n, n)
    assert n >= 3  # a 10-object drop keeps most objects


def test_masks_inside_boxes_and_visible_inside_amodal(scene):
    assert not np.any(scene.visible_masks & ~scene.amodal_masks)
    assert scene.visible_masks.sum(0).max() == 1  # one object seen per pixel
    seg = scene.segmentation
    assert all(np.array_equal(seg == k, m) for k, m in enumerate(scene.visible_masks))
    for masks, boxes in ((scene.visible_masks, scene.boxes), (scene.amodal_masks, scene.amodal_boxes)):
        for m, (x1, y1, x2, y2) in zip(masks, boxes.astype(int)):
            assert m.sum() > 0
            inside = np.zeros_like(m)
            inside[y1:y2, x1:x2] = True
            assert not np.any(m & ~inside)
            assert m[y1, :].any() and m[y2 - 1, :].any() and m[:, x1].any() and m[:, x2 - 1].any()  # tight
    assert np.all(scene.visible_masks.sum((1, 2)) >= SceneConfig().min_visible_pixels)


def test_every_edge_is_backed_by_occluding_pixels(scene):
    cfg = SceneConfig()
    for i, j in scene.edges:
        region = scene.visible_masks[i] & scene.amodal_masks[j]
        gap = scene.amodal_depth[j][region] - scene.depth[region]
        assert (gap > cfg.depth_tolerance_m).sum() == scene.occlusion_pixels[i, j] >= cfg.min_occlusion_pixels
    non_edges = scene.occlusion_pixels.copy()
    non_edges[tuple(scene.edges.T)] = 0
    assert non_edges.max(initial=0) < cfg.min_occlusion_pixels


def _hand_scene(build):
    client, _ = new_client("table")
    try:
        bodies = build(client)
        config = SceneConfig(family="table", image_size=128)
        return render_and_label(client, bodies, TOP_DOWN, config)[0]
    finally:
        pb.disconnect(physicsClientId=client)


def test_one_object_on_another():
    def build(c):
        low = box_body(c, [0.08, 0.05, 0.01], [0.0, 0.0, 0.01], rgba=(0.2, 0.6, 0.2, 1))
        high = box_body(c, [0.03, 0.03, 0.01], [0.03, 0.0, 0.03], rgba=(0.8, 0.2, 0.2, 1))
        far = box_body(c, [0.02, 0.02, 0.01], [-0.15, 0.12, 0.01], rgba=(0.2, 0.2, 0.8, 1))
        return [low, high, far]

    s = _hand_scene(build)
    assert s.n == 3
    assert s.edges.tolist() == [[1, 0]]  # the small box obstructs the large one, nothing else
    assert s.tags["two_cycle_pairs"] == []


def _interleaved(c, z_a=(0.02, 0.06), z_b=0.04):
    """A: two plates, low on the left and high on the right; B: one plate at mid height across."""
    shape = lambda he, pos: dict(halfExtents=he, position=pos)
    a_parts = [shape([0.04, 0.03, 0.004], [-0.05, 0.0, z_a[0]]), shape([0.04, 0.03, 0.004], [0.05, 0.0, z_a[1]])]
    col = pb.createCollisionShapeArray([pb.GEOM_BOX] * 2, halfExtents=[p["halfExtents"] for p in a_parts],
                                       collisionFramePositions=[p["position"] for p in a_parts], physicsClientId=c)
    vis = pb.createVisualShapeArray([pb.GEOM_BOX] * 2, halfExtents=[p["halfExtents"] for p in a_parts],
                                    visualFramePositions=[p["position"] for p in a_parts],
                                    rgbaColors=[[0.9, 0.7, 0.1, 1]] * 2, physicsClientId=c)
    a = pb.createMultiBody(0, col, vis, [0, 0, 0], physicsClientId=c)
    b = box_body(c, [0.1, 0.012, 0.004], [0.0, 0.0, z_b], rgba=(0.1, 0.4, 0.9, 1))
    return [a, b]


def test_interleaved_objects_give_a_two_cycle():
    s = _hand_scene(_interleaved)
    assert sorted(s.edges.tolist()) == [[0, 1], [1, 0]]
    assert s.tags["two_cycle_pairs"] == [[0, 1]] and all(s.tags["edge_in_two_cycle"])
    assert s.occlusion_pixels[0, 1] > 0 and s.occlusion_pixels[1, 0] > 0


def test_physical_label_lifts_what_rests_on_an_object():
    client, _ = new_client("table")
    try:
        low = box_body(client, [0.06, 0.06, 0.02], [0.0, 0.0, 0.02], mass=0.2)
        high = box_body(client, [0.03, 0.03, 0.015], [0.0, 0.0, 0.056], mass=0.05)
        for _ in range(120):
            pb.stepSimulation(physicsClientId=client)
        edges = lift_label(client, [low, high], SceneConfig(family="table"))
    finally:
        pb.disconnect(physicsClientId=client)
    assert edges.tolist() == [[1, 0]]  # lifting the low box carries the high one; not the reverse


@pytest.mark.parametrize("kwargs, match", [
    (dict(family="shelf"), "family must be one of bin, table"),
    (dict(image_size=32), "image_size must be an integer >= 64"),
    (dict(min_objects=-1), "min_objects must be a non-negative integer"),
    (dict(min_objects=5, max_objects=2), "must not exceed"),
    (dict(depth_tolerance_m=-0.1), "depth_tolerance_m must be a non-negative number"),
])
def test_bad_configurations_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SceneConfig(**kwargs)


def test_bad_arguments_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="seed"):
        simulate_scene(-1)
    with pytest.raises(ValueError, match="n_objects"):
        simulate_scene(0, n_objects=-2)
    with pytest.raises(ValueError, match="family"):
        simulate_scene(0, family="shelf")
    with pytest.raises(ValueError, match="image_size"):
        simulate_scene(0, image_size=16)
    with pytest.raises(ValueError, match="n_scenes"):
        generate_dataset(tmp_path, n_scenes=-3)
    with pytest.raises(ValueError, match="workers"):
        generate_dataset(tmp_path, n_scenes=3, workers=0)


def test_dataset_is_atomic_resumable_and_keyed_on_its_configuration(tmp_path, monkeypatch):
    folder = generate_dataset(tmp_path, n_scenes=16, seed=3, config=SMALL, workers=2, progress=False)
    shards = sorted(folder.glob("shard-*.npz"))
    assert [p.name for p in shards] == ["shard-00000.npz", "shard-00001.npz"]
    first_mtime = shards[0].stat().st_mtime_ns
    ds = BinSceneDataset(folder)
    assert len(ds) == 16
    item = ds[9]
    assert item["image"].shape == (3, 64, 64) and item["boxes"].shape[1] == 4
    assert item["visible_masks"].shape[0] == item["boxes"].shape[0] == len(item["kinds"])
    light = ds.scene_arrays(9, light=True)
    assert "rgb" not in light and "visible_masks" not in light
    assert np.array_equal(light["edges"], item["edges"].numpy()) and light["tags"] == item["tags"]
    direct = simulate_scene(item["seed"], config=SMALL)
    assert np.array_equal(direct.edges, item["edges"].numpy())
    assert np.array_equal(direct.amodal_masks, item["amodal_masks"].numpy())

    # resume: a missing shard is made again, a whole one is kept untouched
    shards[1].unlink()
    (folder / ".shard-00002.abc.tmp.npz").write_bytes(b"half a file")
    calls = []
    real = dataset_module._make_shard
    monkeypatch.setattr(dataset_module, "_make_shard", lambda job: calls.append(job[1]) or real(job))
    generate_dataset(tmp_path, n_scenes=16, seed=3, config=SMALL, workers=1, progress=False)
    assert calls == [1]
    assert shards[0].stat().st_mtime_ns == first_mtime
    assert not list(folder.glob(".*.tmp*"))
    assert np.array_equal(BinSceneDataset(folder)[9]["edges"], item["edges"])

    # an interrupted write leaves no shard and no temporary file
    def broken(path, **arrays):
        raise KeyboardInterrupt

    import thesislib.results as results_module

    monkeypatch.setattr(results_module.np, "savez_compressed", broken)
    (folder / "shard-00001.npz").unlink()
    with pytest.raises(KeyboardInterrupt):
        generate_dataset(tmp_path, n_scenes=16, seed=3, config=SMALL, workers=1, progress=False)
    assert not (folder / "shard-00001.npz").exists() and not list(folder.glob(".*.tmp*"))
    with pytest.raises(ValueError, match=r"n_scenes must be in \[0, 8\]"):
        BinSceneDataset(folder, n_scenes=16)
    (folder / "shard-00000.npz").rename(folder / "shard-00001.npz")
    with pytest.raises(ValueError, match="missing shards"):
        BinSceneDataset(folder)
    monkeypatch.undo()

    # another configuration or seed never shares the folder
    other = dataset_module.dataset_folder(tmp_path, SceneConfig(**{**SMALL.__dict__, "min_occlusion_pixels": 5}), 3)
    assert other != folder and dataset_module.dataset_folder(tmp_path, SMALL, 4) != folder


def test_a_damaged_shard_is_named_and_remade(tmp_path):
    """A shard truncated after it was written: the reader names it and the way to remake it
    (it used to fail with a bare BadZipFile), and generate_dataset remakes it instead of serving it."""
    folder = generate_dataset(tmp_path, n_scenes=8, seed=5, config=SMALL, workers=1, progress=False)
    shard = folder / "shard-00000.npz"
    manifest = json.loads((folder / "manifest.json").read_text())["shards"]
    assert manifest["shard-00000.npz"]["bytes"] == shard.stat().st_size
    whole = shard.read_bytes()
    shard.write_bytes(whole[: len(whole) // 3])
    with pytest.raises(ValueError, match=r"shard .*shard-00000.npz is missing, unrecorded or damaged.*generate_dataset"):
        BinSceneDataset(folder)[0]
    generate_dataset(tmp_path, n_scenes=8, seed=5, config=SMALL, workers=1, progress=False)
    assert shard.read_bytes() == whole  # remade, byte for byte the same scenes
    assert BinSceneDataset(folder)[0]["boxes"].shape[1] == 4
    # same size, other bytes: the checksum catches what the size cannot
    shard.write_bytes(bytes(len(whole)))
    generate_dataset(tmp_path, n_scenes=8, seed=5, config=SMALL, workers=1, progress=False)
    assert shard.read_bytes() == whole


def test_the_statistics_table_formats_means_fractions_ratios_and_missing_values():
    from thesislib.binpicking.sim.label_stats import STATISTICS_LABELS, format_statistic, statistics_table

    assert format_statistic({"mean": 3.456, "min": 1, "max": 6}) == "3.46"
    assert format_statistic(0.25) == "25.0 %" and format_statistic(1.0) == "100.0 %"
    assert format_statistic(7.25) == "7.2" and format_statistic(None) == "—"
    stats = {family: dict.fromkeys(STATISTICS_LABELS, 0.5) for family in ("bin", "table")}
    stats["table"]["class_imbalance"] = None
    lines = statistics_table(stats).splitlines()
    assert lines[0] == "| quantity | bin | table |" and len(lines) == 2 + len(STATISTICS_LABELS)
    assert lines[4] == "| class imbalance (non-obstructing pairs per obstructing one) | 50.0 % | — |"
