"""Which graph errors cost a pick? Errors injected into the ground-truth graph (notebook 09's
dose–response experiment, beyond the thesis; no model is trained).

Section 3.5's F1 counts every wrong edge alike. A robot that plans with
:func:`~.removal.removal_order` reads only part of the graph: the target's ancestors
(``must_clear_before``) and the edges among them and into the target. Call the true edges whose
head is the target or one of its ancestors **near** and every other true edge **far**. An edge's
tail is an ancestor whenever its head is one, so the near edges are exactly those that
``removal_order`` reads.

**The errors** (:func:`perturb`), on one scene and target, at a rate ``r`` in ``(0, 1]``:

- ``fn`` (false negatives): each true edge of the region (near or far) is dropped with probability
  ``r``, independently;
- ``fp`` (false positives): ``Binomial(m, r)`` absent ordered pairs are added, ``m`` the region's
  true edges (so that a rate is the same expected count of wrong edges as for ``fn``: one false
  edge per true edge at ``r = 1``), drawn uniformly among the absent pairs whose head lies in the
  region (near: the target or an ancestor; far: any other object), capped at how many there are.

The draws use common random numbers: one uniform per true edge of the region and one order of the
absent pairs, the same at every rate (:func:`draw_seed` holds no rate), so the errors of a lower
rate are a subset of a higher one's and an episode's curve over the rates moves one way only.
Invented edges fall anywhere among the absent pairs, including between boxes that do not touch,
where a model rarely errs (the GN scores no such pair): the experiment isolates where an error
lies, not how a real model distributes its errors.

Far errors leave the plan unchanged, by construction: adding or removing an edge into an object
that cannot reach the target changes no path to the target. So a far error costs F1 and nothing
else, and the experiment shows how much of a drop in F1 a robot would never notice. Near false
negatives shrink what the plan clears (the target may then be lifted under an obstructor); near
false positives make the plan clear objects it need not (removals and disturbance).

:data:`CONDITIONS` lists the four kinds of error; each is applied on its own to the same episodes
at each rate of notebook 09's ``dose_rates`` (:func:`draw_seed`).
"""

from __future__ import annotations

import zlib

import numpy as np

from ...arguments import integer, number
from ...graphs import ObstructionGraph
from ...graphs.metrics import edge_confusion

REGIONS = ("near", "far")
ERRORS = ("fn", "fp")
CONDITIONS = tuple((region, error) for region in REGIONS for error in ERRORS)
CONDITION_NAMES = {("near", "fn"): "missed edges near the target", ("near", "fp"): "invented edges near the target",
                   ("far", "fn"): "missed edges far from the target", ("far", "fp"): "invented edges far from the target"}


def near_heads(graph: ObstructionGraph, target: int) -> set[int]:
    """The target and its ancestors: the heads of the near edges."""
    return graph.must_clear_before(target) | {int(target)}


def perturb(graph: ObstructionGraph, target: int, region: str, error: str, rate: float,
            rng: np.random.Generator) -> ObstructionGraph:
    """``graph`` with errors of one kind injected (the module's doc): ``region`` ``"near"`` or
    ``"far"``, ``error`` ``"fn"`` or ``"fp"``, at ``rate`` in ``[0, 1]``, drawn from ``rng``."""
    if region not in REGIONS:
        raise ValueError(f"region must be one of {', '.join(REGIONS)}; got {region!r}")
    if error not in ERRORS:
        raise ValueError(f"error must be one of {', '.join(ERRORS)}; got {error!r}")
    number("rate", rate, low=0, high=1)
    integer("target", target, low=0, high=graph.n - 1, unit="(an object of the graph)")
    heads = near_heads(graph, target)
    in_region = lambda b: (b in heads) == (region == "near")
    edges = [tuple(e) for e in graph.edges.tolist()]
    mine = [e for e in edges if in_region(e[1])]
    u = rng.random(len(mine))  # one uniform per true edge of the region, whatever the rate
    if error == "fn":
        dropped = {e for e, x in zip(mine, u) if x < rate}
        return ObstructionGraph(graph.n, [e for e in edges if e not in dropped])
    present = set(edges)
    absent = [(a, b) for b in range(graph.n) if in_region(b) for a in range(graph.n)
              if a != b and (a, b) not in present]
    order = rng.permutation(len(absent))
    count = min(int((u < rate).sum()), len(absent))  # Binomial(m, rate)
    return ObstructionGraph(graph.n, edges + [absent[i] for i in sorted(order[:count])])


def edge_f1(boxes: np.ndarray, truth: ObstructionGraph, graph: ObstructionGraph) -> float:
    """Section 3.5's F1 of ``graph`` against ``truth`` on the same objects (their ``boxes``)."""
    return float(edge_confusion(boxes, truth.edges, boxes, graph.edges).f1)


def draw_seed(seed: int, family: str, scene_seed: int, target: int, condition: int) -> list[int]:
    """The generator's seed of one episode's draws under one condition (its index in
    :data:`CONDITIONS`), the same at every rate: the notebook's seed, the family (scenes of two
    families share their seeds), the scene's seed and the target."""
    return [int(seed), zlib.crc32(str(family).encode()), int(scene_seed), 11, int(target), int(condition)]


def parse_rates(text: str) -> list[float]:
    """``dose_rates`` (comma-separated rates in ``(0, 1]``) as floats, in increasing order."""
    try:
        rates = [float(r) for r in str(text).split(",")]
    except ValueError:
        raise ValueError(f"dose_rates must be numbers in (0, 1] separated by commas; got {text!r}") from None
    if not rates or any(not 0 < r <= 1 for r in rates) or len(set(rates)) != len(rates):
        raise ValueError(f"dose_rates must be distinct numbers in (0, 1] separated by commas; got {text!r}")
    return sorted(rates)
