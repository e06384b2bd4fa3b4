"""The thesis's precision/recall with typed false positives and negatives (thesis 3.5)."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thesislib.graphs.metrics import (
    EdgeConfusion,
    assign_vertices,
    edge_confusion,
    iou_matrix,
    greedy_assign,
    mean_scores,
    vmrn_confusion,
)
from thesislib.graphs.synthetic import imperfect_detector, random_scene

B = np.array([[0, 0, 10, 10], [20, 0, 30, 10], [0, 20, 10, 30], [20, 20, 30, 30]], dtype=float)


def fp(c):
    return [c.fp[k] for k in (1, 2, 3, 4)]


def fn(c):
    return [c.fn[k] for k in (1, 2, 3, 4)]


def test_perfect_prediction():
    edges = [(0, 1), (1, 0), (2, 3), (1, 3)]
    c = edge_confusion(B, edges, B, edges)
    assert c.tp == 4 and c.fp_total == 0 and c.fn_total == 0
    assert c.precision == c.recall == c.f1 == 1.0
    assert c.tn[1] == 4 * 3 - 4 and sum(c.tn[k] for k in range(2, 8)) == 0


def test_reversed_edge_is_one_fp1_and_one_fn1():
    c = edge_confusion(B, [(0, 1)], B, [(1, 0)])
    assert c.tp == 0 and fp(c) == [1, 0, 0, 0] and fn(c) == [1, 0, 0, 0]
    assert c.precision == 0 and c.recall == 0 and c.f1 == 0


def test_one_direction_of_a_two_cycle():
    c = edge_confusion(B, [(0, 1), (1, 0)], B, [(0, 1)])
    assert c.tp == 1 and fn(c) == [1, 0, 0, 0] and c.fp_total == 0
    assert c.precision == 1.0 and c.recall == 0.5


def test_three_cycle():
    cyc = [(0, 1), (1, 2), (2, 0)]
    assert edge_confusion(B, cyc, B, cyc).tp == 3
    c = edge_confusion(B, cyc, B, [(1, 0), (2, 1), (0, 2)])  # the cycle reversed
    assert c.tp == 0 and c.fp[1] == 3 and c.fn[1] == 3


def test_missed_objects_give_fn_types_2_3_4():
    # only object 0 is detected; edge (1, 0): head assigned -> FN2; (0, 1): tail assigned -> FN3;
    # (1, 2): neither -> FN4
    c = edge_confusion(B[:3], [(1, 0), (0, 1), (1, 2)], B[:1], [])
    assert fn(c) == [0, 1, 1, 1] and c.tp == 0 and c.fp_total == 0
    # true negatives of types 2-4: ordered GT pairs with unassigned endpoints that carry no edge
    assert c.tn[2] == 2 - 1 and c.tn[3] == 2 - 1 and c.tn[4] == 2 - 1


def test_hallucinated_objects_give_fp_types_2_3_4():
    fake = np.array([[100, 100, 110, 110], [200, 200, 210, 210]], float)
    pred = np.concatenate([B[:1], fake])
    c = edge_confusion(B[:1], [], pred, [(1, 0), (0, 1), (1, 2)])
    assert fp(c) == [0, 1, 1, 1] and c.fn_total == 0
    assert c.precision == 0.0 and c.recall == 1.0  # nothing to find: recall 0/0 -> 1
    assert c.tn[5] == 2 - 1 and c.tn[6] == 2 - 1 and c.tn[7] == 2 - 1


def test_duplicate_detection_counts_as_invented_object():
    pred = np.concatenate([B[:2], B[1:2] + 0.5])  # object 1 detected twice
    c = edge_confusion(B[:2], [(0, 1)], pred, [(0, 1), (0, 2)])
    assert c.tp == 1
    assert c.fp[3] == 1  # (0, 2): the tail is assigned, the duplicate head is not
    g2p, p2g = assign_vertices(B[:2], pred)
    assert sorted(p2g.tolist()) == [-1, 0, 1]


def test_threshold_boundary_is_inclusive():
    gt = np.array([[0, 0, 2, 1]], float)
    pred = np.array([[0, 0, 1, 1]], float)  # IoU exactly 1/2
    assert assign_vertices(gt, pred, 0.5)[0].tolist() == [0]
    assert assign_vertices(gt, pred, 0.5 + 1e-9)[0].tolist() == [-1]
    c = edge_confusion(np.concatenate([gt, B[3:]]), [(0, 1)], np.concatenate([pred, B[3:]]), [(0, 1)], 0.5)
    assert c.tp == 1


def test_greedy_and_hungarian_differ():
    gt = np.array([[0, 0, 10, 10], [4, 0, 14, 10]], float)
    # p0 overlaps both (best with gt0), p1 overlaps only gt0
    p0 = [2, 0, 12, 10]
    p1 = [0, 0, 9, 10]
    pred = np.array([p0, p1], float)
    g_greedy, _ = greedy_assign(gt, pred, 0.5)
    g_opt, _ = assign_vertices(gt, pred, 0.5)
    assert g_greedy.tolist() == [0, -1]  # p0 takes gt0 first, p1 finds nothing left
    assert g_opt.tolist() == [1, 0]  # the optimal assignment pairs both
    c = edge_confusion(gt, [(0, 1)], pred, [(1, 0)])
    assert c.tp == 1
    assert vmrn_confusion(gt, [(0, 1)], pred, [(1, 0)]).correct == 0


def test_empty_and_single_object_scenes():
    empty = np.zeros((0, 4))
    c = edge_confusion(empty, [], empty, [])
    assert c.tp == 0 and c.precision == 1.0 and c.recall == 1.0 and c.f1 == 1.0
    c = edge_confusion(B[:1], [], B[:1], [])
    assert c.f1 == 1.0 and sum(c.tn.values()) == 0
    c = edge_confusion(B[:2], [(0, 1)], empty, [])
    assert c.fn[4] == 1 and c.precision == 1.0 and c.recall == 0.0 and c.f1 == 0.0
    assert c.scores(zero_division=0.0)["precision"] == 0.0
    assert np.isnan(c.scores(zero_division=float("nan"))["precision"])


def test_equal_boxes_reduce_to_edge_set_precision_recall():
    rng = np.random.default_rng(3)
    for _ in range(50):
        boxes, gt_edges = random_scene(rng, 8)
        _, pred_edges = random_scene(rng, 8)
        pred_edges = np.concatenate([pred_edges, gt_edges[: len(gt_edges) // 2]])
        c = edge_confusion(boxes, gt_edges, boxes, pred_edges)
        g, p = set(map(tuple, gt_edges.tolist())), set(map(tuple, pred_edges.tolist()))
        assert c.tp == len(g & p)
        assert c.precision == pytest.approx(len(g & p) / len(p) if p else 1.0)
        assert c.recall == pytest.approx(len(g & p) / len(g) if g else 1.0)


def test_invariant_to_permuting_boxes_and_edges():
    rng = np.random.default_rng(5)
    for _ in range(30):
        gb, ge = random_scene(rng, 9)
        pb, pe = imperfect_detector(rng, gb, ge, miss_rate=0.2, hallucination_rate=0.2, edge_error=0.1)
        base = edge_confusion(gb, ge, pb, pe).as_dict()
        pg, pp = rng.permutation(len(gb)), rng.permutation(len(pb))
        inv_g, inv_p = np.argsort(pg), np.argsort(pp)
        ge2 = inv_g[ge] if len(ge) else ge
        pe2 = inv_p[pe] if len(pe) else pe
        assert edge_confusion(gb[pg], ge2[::-1], pb[pp], pe2[::-1]).as_dict() == base


def test_dataset_sum_and_identities():
    rng = np.random.default_rng(7)
    per_image = []
    for _ in range(40):
        gb, ge = random_scene(rng, int(rng.integers(0, 12)))
        pb, pe = imperfect_detector(rng, gb, ge, miss_rate=0.3, hallucination_rate=0.3, edge_error=0.05)
        c = edge_confusion(gb, ge, pb, pe)
        assert c.tp + c.fn_total == len(ge)
        assert c.tp + c.fp_total == len(pe)
        assert all(v >= 0 for v in c.tn.values())
        per_image.append(c)
    total = sum(per_image)
    assert isinstance(total, EdgeConfusion) and total.images == 40
    assert total.tp == sum(c.tp for c in per_image)
    assert total.precision == total.tp / (total.tp + total.fp_total)
    means = mean_scores(per_image)
    assert means["f1"] == pytest.approx(np.mean([c.f1 for c in per_image]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(gt_edges=[(0, 0)]), "self-loop"),
        (dict(gt_edges=[(0, 4)]), "out of range"),
        (dict(pred_edges=[(0, 9)]), "out of range"),
        (dict(gt_boxes=[[5, 0, 1, 1]]), "x2 < x1"),
        (dict(pred_boxes=[[0, 5, 1, 1]]), "y2 < y1"),
        (dict(gt_boxes=[[0, 0, np.nan, 1]]), "finite"),
        (dict(gt_boxes=[[0, 0, 1]]), "shape"),
        (dict(iou_threshold=0.0), "iou_threshold"),
        (dict(iou_threshold=1.5), "iou_threshold"),
    ],
)
def test_bad_input_is_rejected(kwargs, match):
    args = dict(gt_boxes=B, gt_edges=[(0, 1)], pred_boxes=B, pred_edges=[(1, 0)], iou_threshold=0.5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        edge_confusion(**args)


def test_vmrn_metric():
    edges = [(0, 1), (2, 3)]
    v = vmrn_confusion(B, edges, B, edges)
    assert v.recall == v.precision == v.image_accuracy == 1.0 and v.gt_triplets == 6
    v = vmrn_confusion(B, edges, B, [(0, 1)])
    assert v.correct == 5 and v.images_correct == 0
    v = vmrn_confusion(B, edges, B, [(0, 1)], count_no_relationship=False)
    assert (v.correct, v.gt_triplets, v.pred_triplets) == (1, 2, 1)
    # a 2-cycle predicted as one direction is a wrong pair under VMRN's rule too
    assert vmrn_confusion(B, [(0, 1), (1, 0)], B, [(0, 1)], count_no_relationship=False).correct == 0
    total = sum([vmrn_confusion(B, edges, B, edges), vmrn_confusion(B, edges, B, [])])
    assert total.images == 2 and total.image_accuracy == 0.5


# ------------------------------------------------------------------ brute-force reference


def _iou(a, b):
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _assignments(n, m, allowed):
    """Every injective partial map {gt -> pred} using allowed pairs only."""
    def rec(i, used):
        if i == n:
            yield {}
            return
        for rest in rec(i + 1, used):
            yield rest
        for j in range(m):
            if j not in used and allowed[i][j]:
                for rest in rec(i + 1, used | {j}):
                    yield {i: j, **rest}
    return rec(0, frozenset())


def _count_by_definition(n, m, gt_edges, pred_edges, g2p):
    """Count every category by walking all ordered pairs, straight from the thesis's text."""
    p2g = {j: i for i, j in g2p.items()}
    G, P = set(gt_edges), set(pred_edges)
    out = {"tp": 0, **{f"fn{k}": 0 for k in range(1, 5)}, **{f"fp{k}": 0 for k in range(1, 5)},
           **{f"tn{k}": 0 for k in range(1, 8)}}

    def typ(t_ok, h_ok):
        return 1 if t_ok and h_ok else 2 if h_ok else 3 if t_ok else 4

    for a in range(n):
        for b in range(n):
            if a == b:
                continue
            k = typ(a in g2p, b in g2p)
            claimed = k == 1 and (g2p[a], g2p[b]) in P
            if (a, b) in G:
                out["tp" if claimed else f"fn{k}"] += 1
            elif not claimed:
                out[f"tn{k}"] += 1
    for a in range(m):
        for b in range(m):
            if a == b:
                continue
            k = typ(a in p2g, b in p2g)
            real = k == 1 and (p2g[a], p2g[b]) in G
            if (a, b) in P and not real:
                out[f"fp{k}"] += 1
            elif (a, b) not in P and k > 1:
                out[f"tn{k + 3}"] += 1
    return out


@st.composite
def cases(draw):
    def boxes(k):
        out = []
        for _ in range(k):
            x1, y1 = draw(st.integers(0, 6)), draw(st.integers(0, 6))
            out.append([x1, y1, x1 + draw(st.integers(0, 4)), y1 + draw(st.integers(0, 4))])
        return np.asarray(out, float).reshape(-1, 4)

    def edges(k):
        pairs = [(a, b) for a in range(k) for b in range(k) if a != b]
        return draw(st.lists(st.sampled_from(pairs), unique=True, max_size=8)) if pairs else []

    n, m = draw(st.integers(0, 5)), draw(st.integers(0, 5))
    thr = draw(st.sampled_from([0.2, 1 / 3, 0.5, 0.75, 1.0]))
    return boxes(n), edges(n), boxes(m), edges(m), thr


@settings(max_examples=300, deadline=None)
@given(cases())
def test_against_brute_force(case):
    gb, ge, pb, pe, thr = case
    n, m = len(gb), len(pb)
    iou = [[_iou(gb[i], pb[j]) for j in range(m)] for i in range(n)]
    allowed = [[iou[i][j] >= thr for j in range(m)] for i in range(n)]
    candidates = list(_assignments(n, m, allowed))
    totals = [sum(iou[i][j] for i, j in a.items()) for a in candidates]
    best = max(totals)
    optimal = [a for a, t in zip(candidates, totals) if t >= best - 1e-9]

    g2p, _ = assign_vertices(gb, pb, thr)
    ours = {i: int(j) for i, j in enumerate(g2p) if j >= 0}
    assert sum(iou[i][j] for i, j in ours.items()) == pytest.approx(best, abs=1e-9)
    assert all(allowed[i][j] for i, j in ours.items())

    c = edge_confusion(gb, ge, pb, pe, thr)
    got = {"tp": c.tp, **{f"fn{k}": c.fn[k] for k in range(1, 5)}, **{f"fp{k}": c.fp[k] for k in range(1, 5)},
           **{f"tn{k}": c.tn[k] for k in range(1, 8)}}
    assert got == _count_by_definition(n, m, ge, pe, ours)
    # ties aside, our optimum is one of the brute force's optima
    assert ours in optimal


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 6), st.integers(0, 6), st.randoms(use_true_random=False))
def test_iou_matches_torchvision(n, m, rnd):
    import torch
    from torchvision.ops import box_iou

    rng = np.random.default_rng(rnd.randint(0, 2**32 - 1))
    a, b = rng.uniform(0, 50, (n, 4)), rng.uniform(0, 50, (m, 4))
    for x in (a, b):
        x[:, 2:] = x[:, :2] + np.abs(x[:, 2:] - x[:, :2])
    expected = box_iou(torch.from_numpy(a), torch.from_numpy(b)).numpy().reshape(n, m)
    np.testing.assert_allclose(iou_matrix(a, b), expected, rtol=1e-12, atol=1e-15)
