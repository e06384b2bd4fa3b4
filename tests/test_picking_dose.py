"""Notebook 09's dose–response (thesislib.binpicking.picking.dose): errors injected into the
ground-truth graph near and far from the target, the plan they leave, and the report."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from thesislib.binpicking.picking import dose
from thesislib.binpicking.picking.dose import CONDITIONS, edge_f1, near_heads, parse_rates, perturb
from thesislib.binpicking.picking.removal import removal_order
from thesislib.graphs import ObstructionGraph

# 3 -> 2 -> 1 -> 0 (the target 0); 4 -> 5 and 5 -> 4 far from it; 6 alone
CHAIN = ObstructionGraph(7, [(3, 2), (2, 1), (1, 0), (4, 5), (5, 4)])
AREA = np.ones(7)


def edges(graph):
    return {tuple(e) for e in graph.edges.tolist()}


def test_near_edges_are_those_into_the_target_or_its_ancestors():
    assert near_heads(CHAIN, 0) == {0, 1, 2, 3}
    rng = np.random.default_rng(0)
    assert edges(perturb(CHAIN, 0, "near", "fn", 1.0, rng)) == {(4, 5), (5, 4)}
    assert edges(perturb(CHAIN, 0, "far", "fn", 1.0, rng)) == {(3, 2), (2, 1), (1, 0)}
    for region, error in CONDITIONS:  # rate 0 changes nothing
        assert perturb(CHAIN, 0, region, error, 0.0, rng) == CHAIN


def test_invented_edges_point_into_their_region_one_per_true_edge_at_rate_one():
    for seed in range(20):
        near = edges(perturb(CHAIN, 0, "near", "fp", 1.0, np.random.default_rng(seed))) - edges(CHAIN)
        far = edges(perturb(CHAIN, 0, "far", "fp", 1.0, np.random.default_rng(seed))) - edges(CHAIN)
        assert len(near) == 3 and all(b in {0, 1, 2, 3} for _, b in near)  # Binomial(3, 1) = 3
        assert len(far) == 2 and all(b in {4, 5, 6} for _, b in far)
        assert all(a != b for a, b in near | far)


def test_the_count_of_invented_edges_is_capped_by_the_absent_pairs():
    two = ObstructionGraph(2, [(1, 0)])  # the far region is object 1; the only absent pair into it is (0, 1)
    assert edges(perturb(two, 0, "far", "fp", 1.0, np.random.default_rng(0))) == {(1, 0)}  # no far edge: no dose
    both = ObstructionGraph(3, [(1, 0), (2, 1), (0, 2)])  # a 3-cycle: every object near, nothing far to add to
    assert edges(perturb(both, 0, "near", "fp", 1.0, np.random.default_rng(0))) == edges(both) | {(0, 1), (1, 2), (2, 0)}


@st.composite
def graphs(draw):
    n = draw(st.integers(2, 7))
    pairs = [(a, b) for a in range(n) for b in range(n) if a != b]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=12))
    return ObstructionGraph(n, chosen), draw(st.integers(0, n - 1)), draw(st.integers(0, 2 ** 31))


@settings(max_examples=150, deadline=None)
@given(graphs(), st.sampled_from(["fn", "fp"]), st.floats(0, 1))
def test_far_errors_never_change_the_plan(case, error, rate):
    graph, target, seed = case
    changed = perturb(graph, target, "far", error, rate, np.random.default_rng(seed))
    assert changed.must_clear_before(target) == graph.must_clear_before(target)
    assert removal_order(changed, target, AREA[:graph.n]) == removal_order(graph, target, AREA[:graph.n])


@settings(max_examples=150, deadline=None)
@given(graphs(), st.sampled_from(["near", "far"]), st.floats(0, 1))
def test_missed_edges_only_remove_and_invented_edges_only_add(case, region, rate):
    graph, target, seed = case
    fewer = perturb(graph, target, region, "fn", rate, np.random.default_rng(seed))
    more = perturb(graph, target, region, "fp", rate, np.random.default_rng(seed))
    assert edges(fewer) <= edges(graph) <= edges(more)
    assert fewer.must_clear_before(target) <= graph.must_clear_before(target) <= more.must_clear_before(target)


def test_the_plan_covers_the_need_as_often_as_no_near_edge_is_dropped():
    """On the chain the plan still clears 1, 2 and 3 only when none of the three near edges is
    dropped: probability (1 - r)^3, decreasing in r; 4,000 draws per rate."""
    need = CHAIN.must_clear_before(0)
    covered = []
    for r in (0.1, 0.3, 0.6):
        rng = np.random.default_rng(5)
        hits = [need <= set(removal_order(perturb(CHAIN, 0, "near", "fn", r, rng), 0, AREA)) for _ in range(4000)]
        p = (1 - r) ** 3
        assert abs(np.mean(hits) - p) < 4 * np.sqrt(p * (1 - p) / 4000)
        covered.append(np.mean(hits))
    assert covered[0] > covered[1] > covered[2]


def test_f1_of_a_perturbed_graph_is_section_3_5s_on_the_same_boxes():
    boxes = np.array([[0, 0, 10, 10], [20, 0, 30, 10], [40, 0, 50, 10], [60, 0, 70, 10]], float)
    truth = ObstructionGraph(4, [(1, 0), (2, 1)])
    assert edge_f1(boxes, truth, truth) == 1.0
    assert edge_f1(boxes, truth, ObstructionGraph(4, [(1, 0)])) == pytest.approx(2 * 1 * 0.5 / 1.5)  # P 1, R 1/2
    assert edge_f1(boxes, truth, ObstructionGraph(4, [(1, 0), (2, 1), (3, 0)])) == pytest.approx(0.8)  # P 2/3, R 1


def test_bad_rates_and_conditions_are_refused_by_name():
    assert parse_rates("1,0.25,0.5") == [0.25, 0.5, 1.0]
    for text in ("0,0.5", "1.5", "a", "0.5,0.5", ""):
        with pytest.raises(ValueError, match="dose_rates"):
            parse_rates(text)
    with pytest.raises(ValueError, match="region"):
        perturb(CHAIN, 0, "middle", "fn", 0.5, np.random.default_rng(0))
    with pytest.raises(ValueError, match="error"):
        perturb(CHAIN, 0, "near", "tp", 0.5, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rate"):
        perturb(CHAIN, 0, "near", "fn", 1.5, np.random.default_rng(0))


def test_draws_are_seeded_by_the_notebook_the_family_the_scene_the_target_and_the_condition():
    seeds = {str(dose.draw_seed(*args)) for args in [(3, "bin", 30001, 0, 1), (3, "table", 30001, 0, 1),
                                                     (3, "bin", 30002, 0, 1), (3, "bin", 30001, 2, 1),
                                                     (3, "bin", 30001, 0, 2), (4, "bin", 30001, 0, 1)]}
    assert len(seeds) == 6  # scenes of two families share their seeds; their draws do not
    a = perturb(CHAIN, 0, "near", "fn", 0.5, np.random.default_rng(dose.draw_seed(3, "bin", 30001, 0, 0)))
    b = perturb(CHAIN, 0, "near", "fn", 0.5, np.random.default_rng(dose.draw_seed(3, "bin", 30001, 0, 0)))
    assert a == b


def test_a_lower_rates_errors_are_a_subset_of_a_higher_ones():
    """Common random numbers: the same draws at every rate, so the errors grow with the rate."""
    wide = ObstructionGraph(8, [(1, 0), (2, 0), (3, 1), (4, 2), (5, 3), (6, 7), (7, 6)])
    for seed in range(30):
        for error, grow in (("fn", lambda g: set(edges(wide)) - edges(g)), ("fp", lambda g: edges(g) - edges(wide))):
            made = [grow(perturb(wide, 0, "near", error, r, np.random.default_rng(seed))) for r in (0.2, 0.5, 0.9)]
            assert made[0] <= made[1] <= made[2]


def test_the_oracle_on_a_graph_with_its_edge_dropped_lifts_at_once_and_fails():
    from test_picking_simulation import CONFIG, stack  # the two stacked boxes: 1 on 0
    from thesislib.binpicking.picking.simulation import PickingScene, run_episode

    scene = PickingScene.make(0, CONFIG, build=stack())
    missed = perturb(scene.graph, 0, "near", "fn", 1.0, np.random.default_rng(0))
    played = run_episode(scene, 0, "oracle", graph=missed)
    assert played.removed == [] and not played.success
    assert run_episode(scene, 0, "oracle", graph=scene.graph) == run_episode(scene, 0, "oracle")
    with pytest.raises(ValueError, match="graph"):
        run_episode(scene, 0, "direct", graph=missed)


def _episode(success, removed=(), unnecessary=0):
    from thesislib.binpicking.picking.simulation import Episode

    return Episode(policy="oracle", family="bin", seed=1, target=0, success=success, removed=list(removed),
                   unnecessary=unnecessary, failed_picks=0, disturbance_m=0.0, target_rise_m=0.08,
                   max_moved_m=0.0).as_dict()


def test_the_report_pairs_each_condition_with_the_oracle_on_the_same_episodes():
    from thesislib.binpicking.picking.report import dose_metrics

    def scene(ok_near_fn, seed):
        rows = [[r, e, 1.0, 0.5 if (r, e) != ("far", "fp") else 0.8, (r, e) == ("near", "fn"),
                 _episode(ok_near_fn if (r, e) == ("near", "fn") else True, [1])] for r, e in CONDITIONS]
        return {"seed": seed, "target": 0, "oracle": _episode(True, [1]), "doses": rows}

    scenes = [scene(False, k) for k in range(12)] + [scene(True, 12 + k // 2) for k in range(4)]  # 2 targets each
    out, rows = dose_metrics(scenes, [1.0], smallest_effect=0.05)
    assert out["episodes"] == 16 and out["scenes"] == 14 and out["oracle"]["success"]["value"] == 1.0
    near = out["near_fn"][0]
    assert near["success"]["value"] == 0.25 and near["plan_changed"] == 1.0 and near["f1"] == 0.5
    assert near["vs_oracle"]["effect"] == pytest.approx(-0.75) and near["vs_oracle"]["verdict"] != "inconclusive"
    far = out["far_fp"][0]
    assert far["success"]["value"] == 1.0 and far["f1"] == 0.8 and far["vs_oracle"]["effect"] == 0.0
    assert len(rows) == len(CONDITIONS) and rows[0][0] == dose.CONDITION_NAMES[("near", "fn")]
    assert out["confidence"] == pytest.approx(1 - 0.05 / 2)  # the two near rows, one family
    assert [r[-1] for r in rows[2:]] == ["unchanged, by construction"] * 2  # far rows: no plan changed
