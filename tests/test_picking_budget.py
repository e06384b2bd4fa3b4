"""Notebook 09's fixed removal budget (``thesislib.binpicking.picking.budget``) on hand-made graphs."""

import networkx as nx
import numpy as np
import pytest

from thesislib.binpicking.picking.budget import ancestor_scores, budget_plan

# detections 0..5; the target is detection 0. Chains into it: 1 -> 0 (0.9), 2 -> 1 (0.8), 4 -> 2 (0.95),
# 3 -> 0 (0.3); 5 obstructs nothing that reaches the target (5 -> 3 is below, 0 -> 5 goes the other way)
PAIRS = np.array([[1, 0], [2, 1], [4, 2], [3, 0], [0, 5], [5, 4]])
PROBS = np.array([0.9, 0.8, 0.95, 0.3, 0.99, 0.1])


def test_the_score_of_an_object_is_its_strongest_chain_to_the_target_by_its_weakest_edge():
    scores = ancestor_scores(6, PAIRS, PROBS, 0)
    # 1: 0.9; 2: min(0.8, 0.9); 4: min(0.95, 0.8, 0.9); 3: 0.3; 5 -> 4 -> 2 -> 1 -> 0: min(0.1, ...) = 0.1
    np.testing.assert_allclose(scores, [-np.inf, 0.9, 0.8, 0.3, 0.8, 0.1])
    brute = np.full(6, -np.inf)  # by definition: the largest threshold at which v is an ancestor
    for t in sorted(set(PROBS), reverse=True):
        g = nx.DiGraph(list(map(tuple, PAIRS[PROBS >= t])))
        g.add_nodes_from(range(6))
        for v in nx.ancestors(g, 0):
            brute[v] = max(brute[v], t)
    np.testing.assert_allclose(scores, brute)
    with pytest.raises(ValueError, match="probabilities"):
        ancestor_scores(6, PAIRS, PROBS[:3], 0)
    with pytest.raises(ValueError, match="target"):
        ancestor_scores(6, PAIRS, PROBS, 6)


def test_the_budget_takes_the_k_likeliest_ancestors_obstructors_first():
    boxes = np.array([[0, 0, 10, 10], [0, 0, 5, 5], [0, 0, 4, 4], [0, 0, 9, 9], [0, 0, 8, 8], [0, 0, 3, 3]], float)
    objects = np.array([10, 11, 12, 13, 14, 15])  # detection d is object 10 + d
    # k = 1: the likeliest, object 11
    assert budget_plan(boxes, PAIRS, PROBS, objects, 10, 1) == ([11], True)
    # k = 2: 2 and 4 tie at 0.8 and the larger box (4) is chosen; 4 obstructs 1 through 2, so it goes first
    assert budget_plan(boxes, PAIRS, PROBS, objects, 10, 2) == ([14, 11], True)
    # k = 3: 1, 4 and 2; removed obstructors first: 4 before 2 before 1
    assert budget_plan(boxes, PAIRS, PROBS, objects, 10, 3) == ([14, 12, 11], True)
    # a budget larger than the candidates removes every ancestor, the weakest included
    plan, _ = budget_plan(boxes, PAIRS, PROBS, objects, 10, 10)
    assert set(plan) == {11, 12, 13, 14, 15} and plan.index(14) < plan.index(12) < plan.index(11)
    # a detection that is no object is skipped at no cost: the next likeliest takes its place
    missing = objects.copy()
    missing[1] = -1
    plan, _ = budget_plan(boxes, PAIRS, PROBS, missing, 10, 2)
    assert set(plan) == {12, 14}
    # no detection is the target: nothing to plan with; k = 0: nothing to remove
    assert budget_plan(boxes, PAIRS, PROBS, objects, 99, 2) == ([], False)
    assert budget_plan(boxes, PAIRS, PROBS, objects, 10, 0) == ([], True)
    with pytest.raises(ValueError, match="k"):
        budget_plan(boxes, PAIRS, PROBS, objects, 10, -1)


def test_two_models_at_one_budget_remove_as_many_and_differ_in_which():
    boxes = np.array([[0, 0, 10, 10]] * 4, float)
    objects = np.arange(4)
    pairs = np.array([[1, 0], [2, 0], [3, 0]])
    sure_of_1 = budget_plan(boxes, pairs, np.array([0.9, 0.2, 0.1]), objects, 0, 1)[0]
    sure_of_3 = budget_plan(boxes, pairs, np.array([0.1, 0.2, 0.9]), objects, 0, 1)[0]
    assert sure_of_1 == [1] and sure_of_3 == [3]  # the same count, other objects
