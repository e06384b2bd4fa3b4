"""Planning at a fixed removal budget (notebook 09's ``gn_budget`` and ``baseline_budget``).

Matching two models' edge thresholds so that they remove as many objects on average (the design
this replaces) fails where a model plans almost nothing at any threshold: the match is then
degenerate. At a fixed budget each model removes exactly as many objects as the oracle plans in
that episode (``k``), its own ``k`` most likely ancestors of the target, so the two models differ in
*which* objects they remove, never in how many.

**How likely an object obstructs the target** (:func:`ancestor_scores`): the largest edge
threshold at which the object is still an ancestor of the target in the predicted graph, the
graph of the scored pairs whose probability is at least that threshold; the strength of its
strongest chain of obstructions to the target, each chain as strong as its weakest edge (the
widest path). An object with no chain at all is no candidate.

**The plan** (:func:`budget_plan`): the ``k`` candidates of highest score (ties to the larger box,
then the lower index), among the detections that are objects (a detection with no object, a grasp
at nothing, is skipped at no cost, as in every learned policy), removed obstructors first: in the
order :func:`~.removal.removal_order` gives on the predicted graph at the lowest chosen score,
then any chosen object that order leaves out, by score.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ...arguments import integer
from ...graphs import ObstructionGraph
from .removal import removal_order


def ancestor_scores(n: int, pairs: np.ndarray, probabilities: np.ndarray, target: int) -> np.ndarray:
    """``(n,)``: per vertex the largest threshold ``τ`` among ``probabilities`` at which it is an
    ancestor of ``target`` in the graph of the ``pairs`` (``(E, 2)``, ``a`` obstructs ``b``) scored
    at least ``τ``; ``-inf`` for a vertex with no chain to ``target`` (and for ``target`` itself)."""
    integer("n", n, low=1)
    integer("target", target, low=0, high=n - 1, unit="(a vertex)")
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    p = np.asarray(probabilities, float).reshape(-1)
    if len(p) != len(pairs):
        raise ValueError(f"probabilities must hold one value per pair ({len(pairs)}), got {len(p)}")
    scores = np.full(n, -np.inf)
    graph = nx.DiGraph()
    graph.add_nodes_from(range(n))
    order = np.argsort(-p, kind="stable")
    i = 0
    while i < len(order):  # add the edges threshold by threshold, highest first
        level = p[order[i]]
        while i < len(order) and p[order[i]] == level:
            a, b = pairs[order[i]]
            graph.add_edge(int(a), int(b))
            i += 1
        for v in nx.ancestors(graph, target):
            if scores[v] == -np.inf:
                scores[v] = level
    return scores


def budget_plan(boxes: np.ndarray, pairs: np.ndarray, probabilities: np.ndarray, objects: np.ndarray,
                target: int, k: int) -> tuple[list[int], bool]:
    """The removals of a learned policy at budget ``k`` (the module's doc), as objects: ``boxes``
    ``(N, 4)`` the detections, ``pairs`` and ``probabilities`` the model's scored pairs on them,
    ``objects[d]`` the object detection ``d`` is (-1: none), ``target`` the target object. Returns
    the plan and whether a detection is the target (without one there is nothing to plan with)."""
    integer("k", k, low=0)
    objects = np.asarray(objects, np.int64).reshape(-1)
    hits = np.flatnonzero(objects == target)
    if not len(hits) or k == 0:
        return [], bool(len(hits))
    t = int(hits[0])
    scores = ancestor_scores(len(boxes), pairs, probabilities, t)
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    candidates = [d for d in range(len(boxes)) if d != t and objects[d] >= 0 and objects[d] != target
                  and np.isfinite(scores[d])]
    chosen = sorted(candidates, key=lambda d: (-scores[d], -area[d], d))[:k]
    if not chosen:
        return [], True
    floor = min(scores[d] for d in chosen)
    p = np.asarray(probabilities, float).reshape(-1)
    graph = ObstructionGraph(len(boxes), np.asarray(pairs, np.int64).reshape(-1, 2)[p >= floor])
    ordered = [d for d in removal_order(graph, t, area) if d in chosen]
    ordered += sorted(set(chosen) - set(ordered), key=lambda d: (-scores[d], -area[d], d))
    return [int(objects[d]) for d in ordered], True
