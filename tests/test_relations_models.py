"""Edge boxes, the crop function, the relationship modules and the detector of Chapter 3."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from thesislib.binpicking.detection.detector import average_precision, detect, feature_maps, make_detector, train_detector
from thesislib.binpicking.relations.pair_boxes import (box_grid, crop_by_grid_sample, crop_to_box,
                                                       intersection_margin_boxes, union_boxes)
from thesislib.binpicking.relations.models import GraphNetwork, VmrnBaseline, ordered_pairs, pair_targets
from thesislib.binpicking.relations.training import (SceneRecord, choose_threshold, difficulty_scores,
                                                     edge_average_precision, edge_box_coverage, edge_probabilities,
                                                     fit_power_law, predict_edges, scene_counts, score,
                                                     threshold_edges, train_relations, trivial_scores)

T = lambda rows: torch.tensor(rows, dtype=torch.float32)


# --------------------------------------------------------------------------- boxes


def test_union_box_by_hand():
    assert torch.equal(union_boxes(T([[0, 0, 4, 4]]), T([[2, 1, 6, 3]])), T([[0, 0, 6, 4]]))


def test_intersection_with_margin_by_hand():
    a = T([[10, 10, 30, 30], [10, 10, 20, 20], [10, 10, 20, 20], [2, 50, 20, 60]])
    b = T([[20, 15, 40, 25], [23, 10, 30, 20], [26, 10, 30, 20], [0, 40, 10, 70]])
    boxes, defined = intersection_margin_boxes(a, b, margin=2.0, image_size=100)
    # overlapping: the intersection [20, 15, 30, 25] grown by 2 on every side
    assert defined[0] and torch.equal(boxes[0], T([20 - 2, 15 - 2, 30 + 2, 25 + 2]))
    # a gap of 3 px along x: max(x1) - m = 21 < min(x2) + m = 22, so defined, with width 1
    assert defined[1] and torch.equal(boxes[1], T([21, 8, 22, 22]))
    # a gap of 6 px > 2 m: undefined (eq. 3.10)
    assert not defined[2]
    # near the image's left edge: the grown box [0, 48, 12, 62] is clipped at x = 0
    assert defined[3] and torch.equal(boxes[3], T([0, 48, 12, 62]))


def test_intersection_margin_zero_is_the_plain_intersection_and_clipping():
    a, b = T([[0, 0, 10, 10], [0, 0, 10, 10]]), T([[5, 5, 15, 15], [10, 0, 20, 10]])
    boxes, defined = intersection_margin_boxes(a, b, 0.0, 12)
    assert defined.tolist() == [True, False]  # touching boxes have no intersection (strict <, eq. 3.8)
    assert torch.equal(boxes[0], T([5, 5, 10, 10]))
    # margin 3 on a box at the far corner of a 12-px image: clipped to [7, 7, 12, 12]
    boxes, defined = intersection_margin_boxes(T([[8, 8, 11, 11]]), T([[9, 9, 12, 12]]), 3.0, 12)
    assert defined.item() and torch.equal(boxes[0], T([6, 6, 12, 12]))
    # boxes wholly outside the image clip to nothing: undefined
    _, defined = intersection_margin_boxes(T([[20, 20, 30, 30]]), T([[22, 22, 28, 28]]), 1.0, 12)
    assert not defined.item()


def test_bad_boxes_and_margin_are_rejected():
    with pytest.raises(ValueError, match="margin"):
        intersection_margin_boxes(T([[0, 0, 1, 1]]), T([[0, 0, 1, 1]]), -1.0, 10)
    with pytest.raises(ValueError, match="boxes_a"):
        union_boxes(torch.zeros(3), T([[0, 0, 1, 1]]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 90), min_size=4, max_size=4), st.lists(st.floats(0, 90), min_size=4, max_size=4),
       st.floats(0, 10))
def test_intersection_margin_against_brute_force(p, q, margin):
    """B∩m is defined iff the grown intersection and the image share a cell of positive area, and
    then equals that set's bounding box (a grid of points decides it by brute force)."""
    a = T([[min(p[0], p[2]), min(p[1], p[3]), max(p[0], p[2]) + 1, max(p[1], p[3]) + 1]])
    b = T([[min(q[0], q[2]), min(q[1], q[3]), max(q[0], q[2]) + 1, max(q[1], q[3]) + 1]])
    boxes, defined = intersection_margin_boxes(a, b, margin, 100)
    lo = torch.maximum(torch.maximum(a[0, :2], b[0, :2]) - margin, torch.zeros(2))
    hi = torch.minimum(torch.minimum(a[0, 2:], b[0, 2:]) + margin, torch.full((2,), 100.0))
    assert bool(defined) == bool((lo < hi).all())
    if defined:
        assert torch.allclose(boxes[0], torch.cat([lo, hi]))
        assert (boxes[0, :2] >= 0).all() and (boxes[0, 2:] <= 100).all()
        # the box lies within the margin-grown versions of both boxes
        for box in (a[0], b[0]):
            assert (boxes[0, :2] >= box[:2] - margin - 1e-5).all() and (boxes[0, 2:] <= box[2:] + margin + 1e-5).all()


# --------------------------------------------------------------------------- crop, eqs (3.11)-(3.12)


def test_crop_to_box_on_a_hand_made_map():
    # a 2 x 2 map over the box [0, 2] x [0, 2]: cell centres (0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5)
    m = torch.tensor([[[[1.0, 2.0], [3.0, 4.0]]]])
    out = crop_to_box(m, T([[0, 0, 2, 2]]), T([[1, 1, 3, 3]]))
    # the target's cell centres: (1.5, 1.5) lies in the map's box and is a cell centre (value 4); the
    # other three lie outside [0, 2] x [0, 2] and are 0 (eq. 3.12)
    assert torch.allclose(out, torch.tensor([[[[4.0, 0.0], [0.0, 0.0]]]]))
    # the same box: the map itself
    assert torch.allclose(crop_to_box(m, T([[0, 0, 2, 2]]), T([[0, 0, 2, 2]])), m)


def test_crop_to_box_interpolates_a_linear_map_exactly():
    box = T([[0, 0, 8, 8]])
    centres = box_grid(box, 4)[0]  # (4, 4, 2): x along columns, y along rows
    f = lambda p: 1.0 + p[..., 0] + 2.0 * p[..., 1]
    m = f(centres)[None, None]
    target = T([[1, 1.5, 6, 7]])  # its cell centres lie between the map's outer cell centres
    out = crop_to_box(m, box, target, size=5)
    assert torch.allclose(out[0, 0], f(box_grid(target, 5)[0]), atol=1e-5)


def test_crop_to_box_zero_outside_and_border_inside():
    m = torch.ones(1, 3, 4, 4)
    out = crop_to_box(m, T([[0, 0, 4, 4]]), T([[2, 2, 10, 10]]), size=8)
    inside = box_grid(T([[2, 2, 10, 10]]), 8)[0]
    expected = ((inside <= 4).all(-1)).float()
    assert torch.allclose(out[0], expected.expand(3, 8, 8))



@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(0, 6), channels=st.integers(1, 3), s=st.integers(1, 6),
       size=st.integers(1, 7))
def test_crop_to_box_equals_grid_sample_in_values_and_gradients(seed, n, channels, s, size):
    gen = torch.Generator().manual_seed(seed)
    low = torch.rand(n, 2, generator=gen) * 50
    map_boxes = torch.cat([low, low + 1 + torch.rand(n, 2, generator=gen) * 30], 1)
    shift = (torch.rand(n, 2, generator=gen) - 0.5) * 40  # targets partly or wholly outside the map's box
    target_boxes = torch.cat([low + shift, low + shift + 1 + torch.rand(n, 2, generator=gen) * 30], 1)
    if n:
        target_boxes[0] = map_boxes[0]  # the same box: grid points on the map's own cell centres
    maps = torch.randn(n, channels, s, s, generator=gen, requires_grad=True)
    ours, reference = crop_to_box(maps, map_boxes, target_boxes, size), crop_by_grid_sample(
        maps, map_boxes, target_boxes, size)
    assert ours.shape == reference.shape == (n, channels, size, size)
    assert torch.allclose(ours, reference, atol=1e-5)
    if n:
        weights = torch.randn(ours.shape, generator=gen)
        mine, = torch.autograd.grad((ours * weights).sum(), maps)
        theirs, = torch.autograd.grad((reference * weights).sum(), maps)
        assert torch.allclose(mine, theirs, atol=1e-5)


# --------------------------------------------------------------------------- models


def _scene(rng, n, size=64):
    low = rng.uniform(0, size * 0.6, (n, 2))
    wh = rng.uniform(size * 0.15, size * 0.4, (n, 2))
    return torch.as_tensor(np.concatenate([low, np.minimum(low + wh, size)], 1), dtype=torch.float32)


MODELS = {
    "baseline": lambda: VmrnBaseline(in_channels=8, width=4, hidden=16),
    "gn": lambda: GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, margin=2.0),
    "gn_union_plain": lambda: GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, edge_box="union",
                                           embeddings=False, message_passing=False),
    "gn_union_on_intersection_pairs": lambda: GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, margin=2.0,
                                                           edge_box="union", pairs="intersection"),
}


@pytest.mark.parametrize("name", list(MODELS))
def test_shapes_and_gradients(name):
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    model = MODELS[name]()
    features = torch.randn(2, 8, 8, 8)
    boxes = [_scene(rng, 5), _scene(rng, 3)]
    out = model(features, boxes, 64)
    assert len(out) == 2
    for (pairs, logits), b in zip(out, boxes):
        assert pairs.shape[1] == 2 and logits.shape == (len(pairs),)
        assert torch.equal(pairs, model.candidate_pairs(b, 64))
        assert (pairs[:, 0] != pairs[:, 1]).all()
    if name in ("baseline", "gn_union_plain"):
        assert [len(p) for p, _ in out] == [20, 6]  # every ordered pair
    torch.cat([lg for _, lg in out]).sum().backward()
    missing = [n for n, p in model.named_parameters() if p.grad is None or not torch.isfinite(p.grad).all()]
    assert not missing
    assert sum(float(p.grad.abs().sum()) for p in model.parameters()) > 0


def test_gn_scores_exactly_the_pairs_with_a_defined_edge_box():
    model = GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, margin=1.0)
    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15], [40, 40, 50, 50], [11, 0, 20, 4]])
    pairs = {tuple(p) for p in model.candidate_pairs(boxes, 64).tolist()}
    # 0-1 overlap, 1-3 overlap, 0-3 are 1 px apart (defined with margin 1), 2 is alone
    assert pairs == {(0, 1), (1, 0), (1, 3), (3, 1), (0, 3), (3, 0)}


@pytest.mark.parametrize("name", list(MODELS))
def test_relabelling_objects_relabels_the_predictions(name):
    torch.manual_seed(1)
    rng = np.random.default_rng(1)
    model = MODELS[name]()
    # a few training-mode passes give the batch norms non-trivial running statistics
    for _ in range(3):
        model(torch.randn(2, 8, 8, 8), [_scene(rng, 6), _scene(rng, 4)], 64)
    model.eval()
    features, boxes = torch.randn(1, 8, 8, 8), _scene(rng, 6)
    perm = torch.tensor([3, 0, 5, 1, 4, 2])  # new object k is old object perm[k]
    with torch.no_grad():
        (pairs, logits), = model(features, [boxes], 64)
        (pairs_p, logits_p), = model(features, [boxes[perm]], 64)
    old = {tuple(p): float(v) for p, v in zip(pairs.tolist(), logits)}
    new = {(int(perm[a]), int(perm[b])): float(v) for (a, b), v in zip(pairs_p.tolist(), logits_p)}
    assert old.keys() == new.keys() and len(old) > 0
    assert max(abs(old[k] - new[k]) for k in old) < 1e-4


def test_direction_needs_the_vertex_crops_or_the_embeddings():
    """With neither message passing nor box embeddings, a pair's two directions see the same input
    (the edge box is symmetric), so the GN cannot tell (a, b) from (b, a); with either, it can."""
    torch.manual_seed(2)
    features, boxes = torch.randn(1, 8, 8, 8), T([[0, 0, 40, 40], [20, 20, 60, 60]])
    for embeddings, message_passing, symmetric in ((False, False, True), (True, False, False), (False, True, False)):
        model = GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, embeddings=embeddings,
                             message_passing=message_passing).eval()
        with torch.no_grad():
            (pairs, logits), = model(features, [boxes], 64)
        assert pairs.tolist() == [[0, 1], [1, 0]]
        assert (abs(float(logits[0] - logits[1])) < 1e-6) == symmetric


def test_union_box_variant_can_score_the_intersection_pairs():
    """The ablation's union-box variant scores the same pairs as B∩m, so that the edge box is the
    only change; the all-pairs union scores every ordered pair."""
    rng = np.random.default_rng(7)
    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15], [40, 40, 50, 50], [11, 0, 20, 4]])
    kw = dict(in_channels=8, width=4, vec=8, hidden=16, margin=1.0)
    inter = GraphNetwork(**kw).candidate_pairs(boxes, 64)
    union_same = GraphNetwork(**kw, edge_box="union", pairs="intersection")
    assert torch.equal(union_same.candidate_pairs(boxes, 64), inter)
    assert len(GraphNetwork(**kw, edge_box="union").candidate_pairs(boxes, 64)) == 12
    e_box, defined = union_same.edge_boxes(boxes, inter, 64)
    assert defined.all() and torch.equal(e_box, union_boxes(boxes[inter[:, 0]], boxes[inter[:, 1]]))
    torch.manual_seed(0)
    (pairs, logits), = union_same.eval()(torch.randn(1, 8, 8, 8), [_scene(rng, 5)], 64)
    assert logits.shape == (len(pairs),)
    with pytest.raises(ValueError, match="pairs='all' needs edge_box='union'"):
        GraphNetwork(pairs="all")
    with pytest.raises(ValueError, match="pairs must be one of"):
        GraphNetwork(edge_box="union", pairs="some")


def test_bad_model_arguments_are_rejected():
    with pytest.raises(ValueError, match="edge_box"):
        GraphNetwork(edge_box="box")
    with pytest.raises(ValueError, match="blocks"):
        GraphNetwork(blocks=0)
    with pytest.raises(ValueError, match="boxes must hold one"):
        VmrnBaseline(in_channels=8)(torch.randn(2, 8, 4, 4), [T([[0, 0, 1, 1]])], 32)


def test_pair_targets_and_ordered_pairs():
    assert ordered_pairs(3).tolist() == [[0, 1], [0, 2], [1, 0], [1, 2], [2, 0], [2, 1]]
    assert pair_targets(ordered_pairs(3), [[2, 0], [0, 1]], 3).tolist() == [1, 0, 0, 0, 1, 0]


@pytest.mark.parametrize("name", ["baseline", "gn"])
def test_overfits_three_scenes_to_f1_one(name):
    torch.manual_seed(0)
    rng = np.random.default_rng(3)
    records = []
    for k in range(3):
        boxes = _scene(rng, 5)
        model = MODELS["gn"]()
        candidates = model.candidate_pairs(boxes, 64).numpy()
        edges = candidates[rng.random(len(candidates)) < 0.3]
        records.append(SceneRecord(torch.randn(8, 8, 8), boxes, edges.reshape(-1, 2)))
    model = (VmrnBaseline(in_channels=8, width=8, hidden=32) if name == "baseline"
             else GraphNetwork(in_channels=8, width=8, vec=16, hidden=32, margin=2.0))
    assert sum(len(r.edges) for r in records) >= 3
    history = train_relations(model, records, 64, iterations=300, batch=3, lr=3e-3, progress=False)
    assert history["pos_weight"] > 1
    predicted = predict_edges(model, records, 64)
    assert score(records, predicted)["thesis"]["f1"] == 1.0
    assert trivial_scores(records)["all_positive"]["f1"] < 0.9


def test_a_skipped_batch_still_reaches_its_checkpoint():
    """A batch with fewer than two scored pairs is skipped; its checkpoint used to be skipped too,
    so a run could miss evaluations and report a stale final score."""
    rng = np.random.default_rng(0)
    lonely = SceneRecord(torch.randn(8, 8, 8), T([[0, 0, 10, 10]]), np.zeros((0, 2), np.int64))  # no pair at all
    busy = SceneRecord(torch.randn(8, 8, 8), _scene(rng, 4), np.array([[0, 1]]))
    seen = []
    history = train_relations(MODELS["baseline"](), [lonely, busy], 64, iterations=6, batch=1, progress=False,
                              checkpoints=range(7), on_checkpoint=lambda m: seen.append(1) or {})
    assert history["checkpoints"] == list(range(7)) and len(seen) == 7
    assert 0 < len(history["loss"]) < 6  # some batches were skipped, some trained


def test_thresholds_counts_and_average_precision_by_hand():
    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15], [8, 0, 20, 6]])
    record = SceneRecord(torch.zeros(8, 8, 8), boxes, np.array([[0, 1], [1, 2]]))
    probs = [(np.array([[0, 1], [1, 0], [1, 2], [2, 1]]), np.array([0.9, 0.6, 0.4, 0.1]))]
    assert [p.tolist() for p in threshold_edges(probs, 0.5)] == [[[0, 1], [1, 0]]]
    assert scene_counts([record], threshold_edges(probs, 0.5)).tolist() == [[1, 1, 1]]
    assert scene_counts([record], threshold_edges(probs, 0.3)).tolist() == [[2, 1, 0]]
    t, f1 = choose_threshold([record], probs, grid=(0.3, 0.5, 0.95))
    assert (t, f1) == (0.3, pytest.approx(0.8))
    # ranks: (0,1) hit, (1,0) miss, (1,2) hit -> precision 1 and 2/3 at the hits, over 2 true edges
    assert edge_average_precision([record], probs) == pytest.approx((1 + 2 / 3) / 2)
    # a true edge never scored adds 0: same ranking, a third true edge (2, 0) that is not among the pairs
    unscored = SceneRecord(record.features, boxes, np.array([[0, 1], [1, 2], [2, 0]]))
    assert edge_average_precision([unscored], probs) == pytest.approx((1 + 2 / 3) / 3)
    with pytest.raises(ValueError, match="no true edge"):
        edge_average_precision([SceneRecord(record.features, boxes, np.zeros((0, 2), np.int64))], probs)


def test_probabilities_agree_with_predictions():
    torch.manual_seed(0)
    rng = np.random.default_rng(1)
    records = [SceneRecord(torch.randn(8, 8, 8), _scene(rng, 4), np.array([[0, 1]])) for _ in range(3)]
    model = MODELS["gn"]()
    probs = edge_probabilities(model, records, 64)
    for t in (0.2, 0.5, 0.8):
        assert all(np.array_equal(a, b) for a, b in zip(threshold_edges(probs, t), predict_edges(model, records, 64, threshold=t)))


# --------------------------------------------------------------------------- metrics around the models


def test_difficulty_scores_by_hand():
    # edges 0->1 and 1->0 (a 2-cycle), 2->3 small; the prediction finds 0->1, and 3->2 (wrong way)
    record = SceneRecord(torch.zeros(1, 1, 1), torch.zeros(4, 4), np.array([[0, 1], [1, 0], [2, 3]]),
                         tags={"edge_in_two_cycle": [True, True, False], "small_overlap": [False, False, True],
                               "occluded_boundary_fraction": [0.0, 0.0, 0.5]})
    out = difficulty_scores([record], [np.array([[0, 1], [3, 2]])])
    assert out["cycles"]["tp"] == 1 and out["cycles"]["fn"] == 1 and out["cycles"]["fp"] == 0
    assert out["small_overlap"]["tp"] == 0 and out["small_overlap"]["fp"] == 1 and out["small_overlap"]["fn"] == 1
    assert out["small_overlap"]["f1"] == 0.0
    assert out["related"]["tp"] == 1 and out["related"]["fp"] == 1 and out["related"]["fn"] == 2


def test_difficulty_scores_are_undefined_without_tagged_edges():
    # no 2-cycle and no simulator tags (as in VMRD): the tags score None, not a perfect 1.0
    record = SceneRecord(torch.zeros(1, 1, 1), torch.zeros(2, 4), np.array([[0, 1]]),
                         tags={"edge_in_two_cycle": [False]})
    out = difficulty_scores([record], [np.zeros((0, 2), np.int64)])
    for tag in ("cycles", "small_overlap", "occluded_boundary"):
        assert out[tag]["tagged_edges"] == 0 and out[tag]["f1"] is None and out[tag]["precision"] is None
    assert out["related"]["f1"] == 0.0 and out["related"]["recall"] == 0.0


def test_power_law_fit_recovers_the_exponent():
    n = np.array([2, 4, 8, 16, 32])
    fit = fit_power_law(n, 3e-4 * n ** 1.7)
    assert abs(fit["k"] - 1.7) < 1e-9 and abs(fit["a"] - 3e-4) < 1e-12
    with pytest.raises(ValueError):
        fit_power_law([1], [1.0])


# --------------------------------------------------------------------------- detector


def test_average_precision_by_hand():
    gt = [np.array([[0, 0, 10, 10], [20, 20, 30, 30]], np.float32)]
    hit1, miss, hit2 = [0, 0, 10, 10], [50, 50, 60, 60], [20, 20, 30, 31]
    det = [(np.array([hit1, miss, hit2], np.float32), np.array([0.9, 0.8, 0.7]))]
    out = average_precision(gt, det)
    # precision 1 at recall 1/2, then 2/3 at recall 1: AP = 0.5 * 1 + 0.5 * 2/3
    assert out["ap"] == pytest.approx(0.5 + 0.5 * 2 / 3) and out["recall"] == 1.0
    # a duplicate of a found box is a false positive
    dup = [(np.array([hit1, hit1], np.float32), np.array([0.9, 0.8]))]
    assert average_precision(gt, dup)["ap"] == pytest.approx(0.5)
    perfect = [(gt[0], np.array([0.5, 0.4]))]
    assert average_precision(gt, perfect)["ap"] == pytest.approx(1.0)


def test_detector_trains_detects_and_gives_the_feature_map():
    torch.manual_seed(0)
    model = make_detector(64, channels=16, width=8)
    images = torch.rand(2, 3, 64, 64)
    boxes = [np.array([[5, 5, 30, 30]], np.float32), np.array([[10, 20, 50, 60], [0, 0, 20, 15]], np.float32)]
    before = [p.detach().clone() for p in model.backbone.parameters()]
    losses = train_detector(model, images, boxes, iterations=2, batch=2, progress=False)
    assert len(losses) == 2 and all(np.isfinite(losses))
    assert any(not torch.equal(a, b) for a, b in zip(before, model.backbone.parameters()))
    dets = detect(model, images)
    assert len(dets) == 2 and all(b.shape[1] == 4 and len(b) == len(s) for b, s in dets)
    assert feature_maps(model, images).shape == (2, 16, 8, 8)
    with pytest.raises(ValueError, match="iterations"):
        train_detector(model, images, boxes, iterations=0)


def test_edge_box_coverage_counts_the_edges_the_model_can_score():
    model = GraphNetwork(in_channels=8, width=4, vec=8, hidden=16, margin=1.0)
    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15], [40, 40, 50, 50]])
    # 0->1 has a defined B∩m; 2->0 does not (30 px apart)
    record = SceneRecord(torch.zeros(8, 4, 4), boxes, np.array([[0, 1], [2, 0]]))
    assert edge_box_coverage(model, [record], 64) == 0.5
    assert edge_box_coverage(VmrnBaseline(in_channels=8), [record], 64) == 1.0


def test_main_effects_average_each_factor_over_the_others():
    """A factor's main effect is the mean over the four settings of the other two factors of the F1
    difference between its on and off variants (each F1 from summed counts)."""
    from thesislib.binpicking.relations.ablation import ABLATION, FACTORS, ablation_key, main_effects
    from thesislib.stats import f1_from_counts

    rng = np.random.default_rng(2)
    counts = {ablation_key(*v): rng.integers(0, 6, size=(2, 15, 3)) for v in ABLATION}
    counts[ablation_key("intersection", True, True)][:, :, 0] += 20  # the full model finds much more
    effects = main_effects(counts)
    assert list(effects) == list(FACTORS)
    f1 = {k: f1_from_counts(c).mean() for k, c in counts.items()}
    want = np.mean([f1[ablation_key("intersection", e, m)] - f1[ablation_key("union", e, m)]
                    for e in (True, False) for m in (True, False)])
    assert effects[FACTORS[0]].effect == pytest.approx(want)
    want_mp = np.mean([f1[ablation_key(b, e, True)] - f1[ablation_key(b, e, False)]
                       for b in ("intersection", "union") for e in (True, False)])
    assert effects[FACTORS[2]].effect == pytest.approx(want_mp) and effects[FACTORS[2]].n == 2


def test_thresholds_are_chosen_on_validation_and_reported_on_test(monkeypatch):
    """Validation and test scenes whose best thresholds differ: on validation every threshold in
    (0.2, 0.4] is perfect (0.4, nearest 0.5, is taken); on test only those above 0.6 are. The
    threshold is validation's, and the test scores are taken at it."""
    from thesislib.binpicking.relations import protocol as relation_experiment

    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15], [8, 0, 20, 6]])
    pairs = np.array([[0, 1], [1, 0], [1, 2], [2, 1]])
    val = [SceneRecord(torch.zeros(8, 8, 8), boxes, np.array([[0, 1], [1, 2]]), boxes.numpy())]
    test = [SceneRecord(torch.ones(8, 8, 8), boxes, np.array([[0, 1]]), boxes.numpy())]  # a perfect detector
    probs = {0.0: [(pairs, np.array([0.9, 0.2, 0.4, 0.1]))], 1.0: [(pairs, np.array([0.9, 0.6, 0.4, 0.1]))]}
    monkeypatch.setattr(relation_experiment, "edge_probabilities",
                        lambda model, records, size, boxes: probs[float(records[0].features[0, 0, 0])])
    out = relation_experiment.held_out_scores(None, val, test, 64, "gt")
    assert out["threshold"] == 0.4 and out["val_f1"] == 1.0
    # at 0.4 the test scene predicts (0, 1), (1, 0), (1, 2): one hit, two false positives
    assert out["counts"].tolist() == [[1, 2, 0]] and out["test_f1"] == pytest.approx(0.5)
    assert out["test_ap"] == pytest.approx(1.0)  # the one true edge ranks first
    assert "test_ap" not in relation_experiment.held_out_scores(None, val, test, 64, "pred")


def test_average_precision_does_not_depend_on_the_order_of_ties():
    boxes = T([[0, 0, 10, 10], [5, 5, 15, 15]])
    record = SceneRecord(torch.zeros(8, 8, 8), boxes, np.array([[0, 1]]))
    one = [(np.array([[0, 1], [1, 0]]), np.array([0.7, 0.7]))]
    other = [(np.array([[1, 0], [0, 1]]), np.array([0.7, 0.7]))]
    assert edge_average_precision([record], one) == edge_average_precision([record], other) == pytest.approx(0.5)
