"""The detector of Chapter 3: ignored regions, the score threshold, anchors, depth, the cache, and
training where ``device`` says."""

import json

import numpy as np
import pytest
import torch

from thesislib.binpicking.detection.detector import (_ranked_hits, anchor_sizes_for, as_float, choose_score_threshold, depth_channel,
                                                     detect, drop_ignored, feature_maps, make_detector, train_detector)
from thesislib.binpicking.detection.detector_cache import DetectorSettings, cached_detector, detector_key
from thesislib.binpicking.relations.models import GraphNetwork
from thesislib.binpicking.relations.training import SceneRecord, edge_probabilities, fragment_free_counts, train_relations
from thesislib.binpicking.sources import LabelledImage, to_tensors

DEVICES = ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device"))]


def _anchor_labels(model, anchors, boxes, labels):
    target = {"boxes": torch.tensor(boxes, dtype=torch.float32), "labels": torch.tensor(labels)}
    return model.rpn.assign_targets_to_anchors([torch.tensor(anchors, dtype=torch.float32)], [target])[0][0]


def test_an_ignored_box_makes_no_positive_anchor_and_no_negative_near_it():
    model = make_detector(64, channels=8, width=8)
    anchors = [[0, 0, 10, 10], [0, 0, 10, 11], [40, 40, 50, 50]]
    as_object = _anchor_labels(model, anchors, [[0, 0, 10, 10]], [1])
    as_ignored = _anchor_labels(model, anchors, [[0, 0, 10, 10]], [-1])
    assert as_object.tolist() == [1.0, 1.0, 0.0]
    assert as_ignored.tolist() == [-1.0, -1.0, 0.0]  # neither object nor background; far anchors stay negative
    # a real object keeps its positive anchor even where an ignored box overlaps it
    both = _anchor_labels(model, anchors, [[0, 0, 10, 10], [0, 0, 9, 9]], [1, -1])
    assert both.tolist()[:2] == [1.0, 1.0]


def test_the_box_head_skips_proposals_of_an_ignored_box():
    model = make_detector(64, channels=8, width=8)
    proposals = [torch.tensor([[0, 0, 10, 10], [30, 30, 40, 40], [50, 50, 60, 60]], dtype=torch.float32)]
    gt = [torch.tensor([[0, 0, 10, 10], [30, 30, 40, 40]], dtype=torch.float32)]
    _, labels = model.roi_heads.assign_targets_to_proposals(proposals, gt, [torch.tensor([1, -1])])
    assert labels[0].tolist() == [1, -1, 0]
    sampled = model.roi_heads.fg_bg_sampler(labels)  # the sampler draws positives (>= 1) and negatives (0) only
    assert sampled[0][0][1] == 0 and sampled[1][0][1] == 0


def test_training_with_ignored_boxes_runs_and_validates_its_arguments():
    torch.manual_seed(0)
    model = make_detector(64, channels=8, width=8)
    images = (torch.rand(2, 3, 64, 64) * 255).to(torch.uint8)
    boxes = [np.array([[5, 5, 30, 30], [40, 40, 43, 43]], np.float32), np.array([[10, 20, 50, 60]], np.float32)]
    ignore = [np.array([False, True]), np.array([False])]
    seen = []
    losses = train_detector(model, images, boxes, iterations=3, batch=2, progress=False, ignore=ignore,
                            checkpoints=[2], on_checkpoint=lambda t, s: seen.append((t, s)))
    assert len(losses) == 3 and all(np.isfinite(losses)) and [t for t, _ in seen] == [2] and seen[0][1] > 0
    with pytest.raises(ValueError, match="ignore needs one entry per image"):
        train_detector(model, images, boxes, iterations=1, ignore=ignore[:1])
    with pytest.raises(ValueError, match="warm_up"):
        train_detector(model, images, boxes, iterations=1, warm_up=1.0)
    with pytest.raises(ValueError, match="in_channels"):
        make_detector(64, in_channels=2)
    with pytest.raises(ValueError, match="precision must be one of fp32, bf16"):
        train_detector(model, images, boxes, iterations=1, precision="fp16")


def test_mixed_precision_training_keeps_float32_weights_and_moves_them():
    torch.manual_seed(0)
    model = make_detector(64, channels=8, width=8)
    before = [p.detach().clone() for p in model.parameters()]
    images = (torch.rand(2, 3, 64, 64) * 255).to(torch.uint8)
    boxes = [np.array([[5, 5, 30, 30]], np.float32), np.array([[10, 20, 50, 60]], np.float32)]
    losses = train_detector(model, images, boxes, iterations=2, batch=2, progress=False, precision="bf16")
    assert all(np.isfinite(losses))
    assert all(p.dtype == torch.float32 for p in model.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(before, model.parameters()))


def test_detector_precision_auto_follows_the_hardware(monkeypatch):
    import thesislib.binpicking.pipeline as pipeline
    from thesislib.binpicking.pipeline import detector_jobs

    monkeypatch.setattr(detector_jobs, "native_bf16", lambda device: True)
    assert pipeline.detector_precision("auto", "cpu") == "bf16"
    monkeypatch.setattr(detector_jobs, "native_bf16", lambda device: False)
    assert pipeline.detector_precision("auto", "cpu") == "fp32"
    assert pipeline.detector_precision("bf16", "cpu") == "bf16"
    with pytest.raises(ValueError, match="detector_precision must be auto or one of fp32, bf16"):
        pipeline.detector_precision("half", "cpu")
    with pytest.raises(ValueError, match="precision must be one of"):
        DetectorSettings(image_size=64, iterations=1, precision="half")


def _box_f1_by_brute_force(gt, detections, t):
    kept = [(b[s >= t], s[s >= t]) for b, s in detections]
    _, hits, n_gt = _ranked_hits(gt, kept, 0.5)
    tp = hits.sum()
    p, r = (tp / len(hits) if len(hits) else 0.0), tp / n_gt
    return 2 * p * r / (p + r) if tp else 0.0


def test_the_score_threshold_maximises_box_f1_recomputed_at_every_threshold():
    rng = np.random.default_rng(3)
    gt, detections = [], []
    for _ in range(6):
        g = rng.uniform(0, 50, (4, 2))
        g = np.concatenate([g, g + rng.uniform(8, 20, (4, 2))], 1).astype(np.float32)
        jitter = g[rng.integers(0, 4, 7)] + rng.normal(0, 3, (7, 4)).astype(np.float32)
        gt.append(g)
        detections.append((jitter, rng.uniform(0, 1, 7).astype(np.float32)))
    chosen = choose_score_threshold(gt, detections)
    grid = np.round(np.arange(0.05, 0.951, 0.05), 2)
    brute = [_box_f1_by_brute_force(gt, detections, t) for t in grid]
    assert chosen["f1"] == pytest.approx(max(brute))
    assert chosen["threshold"] == pytest.approx(grid[int(np.argmax(brute))])
    with pytest.raises(ValueError, match="no box"):
        choose_score_threshold([np.zeros((0, 4))], [(np.zeros((0, 4)), np.zeros(0))])


def test_drop_ignored_removes_only_detections_of_ignored_objects():
    gt = np.array([[0, 0, 10, 10], [20, 20, 30, 30]], np.float32)
    boxes = np.array([[0, 0, 10, 11], [20, 20, 30, 30], [50, 50, 60, 60]], np.float32)
    kept, scores = drop_ignored(boxes, np.array([0.9, 0.8, 0.7]), gt, np.array([False, True]))
    assert kept.tolist() == boxes[[0, 2]].tolist() and scores.tolist() == pytest.approx([0.9, 0.7])


def test_fragment_free_counts_score_the_same_predictions_without_the_fragments():
    boxes = torch.tensor([[0, 0, 10, 10], [20, 20, 30, 30], [40, 40, 50, 50]], dtype=torch.float32)
    # detections of objects 1 and 2 (the fragment is object 1), and one invented box
    pred = np.array([[20, 20, 30, 30], [40, 40, 50, 50], [70, 70, 80, 80]], np.float32)
    record = SceneRecord(torch.zeros(4, 2, 2), boxes, np.array([[0, 1], [1, 2], [2, 0]]), pred_boxes=pred)
    pairs = np.array([[0, 1], [1, 0], [1, 2], [2, 1]])  # indices into pred
    probabilities = [(pairs, np.array([0.9, 0.2, 0.8, 0.9]))]
    fragment = [np.array([False, True, False])]
    # with every object: predicted 0->1 (gt 1->2, tp), 2->1 (invented box -> gt 2: fp), 1->2 (gt 2 -> invented: fp);
    # missed: 0->1 and 2->0 (object 0 undetected)
    assert fragment_free_counts([record], probabilities, 0.5, [np.zeros(3, bool)]).tolist() == [[1, 2, 2]]
    # without the fragment: gt keeps 2->0 only (renumbered 1->0); the detection of the fragment goes with the one
    # predicted edge touching it (0->1, the true positive); the two edges between object 2 and the invented box stay
    # false positives, and 2->0 is still missed
    assert fragment_free_counts([record], probabilities, 0.5, fragment).tolist() == [[0, 2, 1]]
    with pytest.raises(ValueError, match="fragments of record 0 mark 2 objects"):
        fragment_free_counts([record], probabilities, 0.5, [np.array([False, True])])


def test_vertical_flips_move_the_boxes_with_the_image(monkeypatch):
    """A training batch flipped top-bottom carries its boxes flipped too (checked on the targets the
    model receives)."""
    seen = []
    model = make_detector(64, channels=8, width=8)
    original = model.forward
    monkeypatch.setattr(model, "forward", lambda images, targets: seen.append((images, targets)) or original(images, targets))
    image = torch.zeros(3, 64, 64)
    image[:, 5:15, 10:40] = 1.0
    boxes = [np.array([[10, 5, 40, 15]], np.float32)]
    train_detector(model, image[None], boxes, iterations=8, batch=1, progress=False, seed=1)
    for images, targets in seen:
        (x1, y1, x2, y2), = targets[0]["boxes"].round().int().tolist()
        rows = images[0][0].sum(1).nonzero().flatten()
        cols = images[0][0].sum(0).nonzero().flatten()
        assert (y1, y2 - 1, x1, x2 - 1) == (int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max()))
    assert len({tuple(t[0]["boxes"][0].tolist()) for _, t in seen}) == 4  # all four flips were drawn


def test_anchor_sizes_span_the_objects_geometrically():
    sides = np.arange(10, 110, dtype=np.float32)
    boxes = [np.stack([np.zeros_like(sides), np.zeros_like(sides), sides, sides], 1)]
    sizes = anchor_sizes_for(boxes, count=3, low=0, high=100)
    assert sizes == (10, 33, 109)  # 10, sqrt(10 * 109), 109
    with pytest.raises(ValueError, match="at least one box"):
        anchor_sizes_for([np.zeros((0, 4))])


def test_depth_channel_is_relative_to_the_median_and_far_where_nothing_was_hit():
    depth = np.array([[1.0, 1.1], [np.inf, 0.9]])
    out = depth_channel(depth, span_m=0.2)
    np.testing.assert_allclose(out.numpy(), [[0.5, 0.75], [1.0, 0.25]], atol=1e-6)
    # the same relief seen from a camera 0.5 m higher gives the same channel
    np.testing.assert_allclose(depth_channel(depth + 0.5, span_m=0.2).numpy(), out.numpy(), atol=1e-6)


def test_to_tensors_gives_uint8_images_with_a_depth_channel_and_scaled_visibility():
    image = np.full((40, 80, 3), 200, np.uint8)
    depth = np.full((40, 80), 1.0, np.float32)
    record = LabelledImage(image, [[0, 0, 40, 20]], np.zeros((0, 2)), ("box",), "a", depth=depth,
                           visible_pixels=np.array([400]))
    images, labels = to_tensors([record], 40, depth=True)
    assert images.dtype == torch.uint8 and images.shape == (1, 4, 40, 40)
    assert images[0, 3, :20].float().mean() == pytest.approx(128, abs=1)  # the median depth maps to 0.5
    assert images[0, 3, 20:].min() == 255  # the padding is far
    assert labels[0]["visible_pixels"].tolist() == pytest.approx([100.0])  # half the side: a quarter of the area
    assert as_float(images).max() <= 1.0
    with pytest.raises(ValueError, match="no depth map"):
        to_tensors([LabelledImage(image, [[0, 0, 4, 4]], np.zeros((0, 2)), ("box",), "b")], 40, depth=True)


def _tiny_data():
    torch.manual_seed(0)
    images = (torch.rand(3, 3, 64, 64) * 255).to(torch.uint8)
    boxes = [np.array([[5, 5, 30, 30]], np.float32)] * 3
    return images, boxes


def test_the_detector_cache_trains_once_reads_after_and_retrains_a_corrupt_checkpoint(tmp_path, monkeypatch):
    import thesislib.binpicking.detection.detector_cache as cache

    monkeypatch.setattr(DetectorSettings, "make", lambda self: make_detector(self.image_size, channels=8, width=8,
                                                                             in_channels=self.in_channels))
    images, boxes = _tiny_data()
    settings = DetectorSettings(image_size=64, iterations=2, batch=2)
    first, info = cached_detector(tmp_path, images, boxes, settings, evaluate=lambda m: {"bin": 0.5}, checkpoints=[1, 2])
    assert not info["cached"] and [c["iteration"] for c in info["curve"]] == [1, 2]
    folder = tmp_path / "detectors" / info["key"]
    assert sorted(p.name for p in folder.iterdir()) == [".lock", "detector.pt", "info.json"]  # .lock: one trainer at a time
    second, again = cached_detector(tmp_path, images, boxes, settings)
    assert again["cached"] and again["curve"] == info["curve"]
    assert all(torch.equal(a, b) for a, b in zip(first.state_dict().values(), second.state_dict().values()))
    # another setting or other data is another key
    assert detector_key(images, boxes, None, DetectorSettings(image_size=64, iterations=3, batch=2)) != info["key"]
    assert detector_key(images.flip(-1), boxes, None, settings) != info["key"]
    assert detector_key(images, boxes, [np.array([True])] * 3, settings) != info["key"]
    assert detector_key(images, boxes, None, settings, device="cuda") != info["key"]  # a GPU's detector is not the CPU's
    assert detector_key(images, boxes, None, DetectorSettings(image_size=64, iterations=2, batch=2, precision="bf16")) != info["key"]
    # the RGB detector's key is the same whether the images were loaded with a depth channel or not
    with_depth = torch.cat([images, torch.zeros(3, 1, 64, 64, dtype=torch.uint8)], 1)
    assert detector_key(with_depth[:, :3], boxes, None, settings) == info["key"]
    with monkeypatch.context() as patched:  # other detector code: the small model stays patched in
        patched.setattr(cache, "source_digest", lambda name: "other code")
        assert detector_key(images, boxes, None, settings) != info["key"]
    # a truncated checkpoint fails its checksum and is trained again
    weights = folder / "detector.pt"
    weights.write_bytes(weights.read_bytes()[:100])
    third, redone = cached_detector(tmp_path, images, boxes, settings)
    assert not redone["cached"] and json.loads((folder / "info.json").read_text())["bytes"] == weights.stat().st_size
    assert cache.load_cached(folder, settings)[0] is not None


@pytest.mark.parametrize("device", DEVICES)
def test_detector_and_relations_train_and_predict_on_the_given_device(device):
    images, boxes = _tiny_data()
    model = make_detector(64, channels=8, width=8)
    train_detector(model, images, boxes, iterations=1, batch=2, progress=False, device=device)
    assert next(model.parameters()).device.type == device
    dets = detect(model, images)
    maps = feature_maps(model, images, dtype=torch.float16)
    assert isinstance(dets[0][0], np.ndarray) and maps.dtype == torch.float16 and maps.device.type == device
    relations = GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, margin=2.0)
    box = torch.tensor([[0, 0, 30, 30], [20, 20, 50, 50], [10, 25, 40, 60]], dtype=torch.float32)
    # the maps stay where the detector computed them, as in notebook 03; boxes and edges on the CPU
    records = [SceneRecord(maps[k], box, np.array([[0, 1], [2, 1]]), pred_boxes=box.numpy()) for k in range(3)]
    history = train_relations(relations, records, 64, iterations=2, batch=2, progress=False, device=device)
    assert next(relations.parameters()).device.type == device and len(history["loss"]) == 2
    (pairs, probabilities), *_ = edge_probabilities(relations, records, 64, "pred")
    assert isinstance(probabilities, np.ndarray) and len(pairs) == len(probabilities)


def test_the_perfect_module_keeps_the_true_edges_between_found_objects():
    from thesislib.binpicking.relations.training import oracle_edges, trivial_scores

    boxes = torch.tensor([[0, 0, 10, 10], [20, 20, 30, 30], [40, 40, 50, 50]], dtype=torch.float32)
    pred = np.array([[40, 40, 50, 51], [70, 70, 80, 80], [0, 0, 10, 10]], np.float32)  # objects 2, none, 0
    record = SceneRecord(torch.zeros(4, 2, 2), boxes, np.array([[0, 1], [2, 0], [1, 2]]), pred_boxes=pred)
    assert oracle_edges(record).tolist() == [[0, 2]]  # 2 -> 0 between their detections; edges of object 1 lost
    oracle = trivial_scores([record], "pred")["oracle"]
    assert oracle["precision"] == 1.0 and oracle["recall"] == pytest.approx(1 / 3)


def test_large_maps_spill_to_a_disk_backed_tensor_with_the_same_values(tmp_path):
    images, _ = _tiny_data()
    model = make_detector(64, channels=8, width=8)
    in_memory = feature_maps(model, images, dtype=torch.float16)
    spilled = feature_maps(model, images, dtype=torch.float16, spill_bytes=0, folder=tmp_path)
    assert torch.equal(in_memory, spilled) and spilled.dtype == torch.float16
    assert list(tmp_path.iterdir()) == []  # the file is unlinked at once; its pages live with the tensor
