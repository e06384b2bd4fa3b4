"""The removals a graph asks for before a target (:func:`removal_order`: notebook 09's oracle
and every learned policy plan with it).

Everything that obstructs the target directly or through others
(``ObstructionGraph.must_clear_before``), obstructors before what they obstruct: the strong
components of that subgraph in topological order. A component with more than one member is a
cycle, which no topological order resolves; the documented rule breaks it at the member with the
most visible pixels (the easiest to grasp, and the one most likely on top), then orders the rest
of the component by the same procedure. The target is never removed.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ...graphs import ObstructionGraph


def removal_order(graph: ObstructionGraph, target: int, visible_pixels) -> list[int]:
    """The objects to remove before ``target``, in order (see the module's doc for the rule that
    breaks cycles: the most visible member of a cycle first)."""
    area = np.asarray(visible_pixels, dtype=float)
    if area.shape != (graph.n,):
        raise ValueError(f"visible_pixels must hold one count per object ({graph.n}), got shape {area.shape}")
    need = graph.must_clear_before(target)
    if not need:
        return []

    def order(sub: nx.DiGraph) -> list[int]:
        out = []
        components = nx.condensation(sub)
        for c in nx.topological_sort(components):
            members = components.nodes[c]["members"]
            if len(members) == 1:
                out += list(members)
                continue
            first = max(members - {target}, key=lambda v: (area[v], -v))
            out += [first] + order(sub.subgraph(members - {first}))
        return out

    return [v for v in order(graph.to_networkx().subgraph(need | {target})) if v != target]
