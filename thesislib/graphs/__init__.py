"""Directed obstruction graphs (thesis Section 3.1) and their pair encodings (Section 3.3).

A scene with ``n`` objects is described by the directed graph whose edge ``(i, j)`` says
"object i obstructs object j". There are no self-loops, and cycles -- 2-cycles included --
are allowed: clutter produces them.

The thesis compares three ways of labelling the relations of a scene:

- **c2** (directed, binary): every ordered pair ``(a, b)`` with ``a != b`` is "obstructing" or
  "not obstructing". This is the adjacency matrix of the graph.
- **c4** (unordered pair, four classes): for ``a < b`` the couple ``(c2(a, b), c2(b, a))``.
  It is a bijective re-encoding of c2.
- **c3** (unordered pair, three classes, as VMRN): "a obstructs b", "b obstructs a" or "no
  relationship". A 2-cycle (both directions obstructing) has no c3 label, which is where c3
  loses information; :func:`c3_from_c2` makes the choice explicit.
"""

from __future__ import annotations

from typing import Iterable, Literal

import networkx as nx
import numpy as np

from ..arguments import integer

C3_CLASSES = ("a_obstructs_b", "b_obstructs_a", "no_relationship")
C4_CLASSES = ("neither", "a_obstructs_b", "b_obstructs_a", "both")
TwoCyclePolicy = Literal["raise", "a_obstructs_b", "b_obstructs_a", "no_relationship"]


def as_edge_array(edges: Iterable, n: int, name: str = "edges") -> np.ndarray:
    """Validate ``(tail, head)`` pairs over ``n`` vertices; return a sorted ``(E, 2)`` int array
    without duplicates. Self-loops and indices outside ``[0, n)`` raise ``ValueError``."""
    arr = np.asarray(list(edges) if not isinstance(edges, np.ndarray) else edges)
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must be a sequence of (tail, head) pairs, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.issubdtype(arr.dtype, np.floating) or np.any(arr != np.round(arr)):
            raise ValueError(f"{name} must hold integer vertex indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if arr.min() < 0 or arr.max() >= n:
        bad = arr[(arr < 0).any(1) | (arr >= n).any(1)][0]
        raise ValueError(f"{name} has an index out of range [0, {n}): {tuple(bad.tolist())}")
    loops = arr[:, 0] == arr[:, 1]
    if loops.any():
        raise ValueError(f"{name} has a self-loop ({arr[loops][0, 0]}, {arr[loops][0, 0]}); an object cannot obstruct itself")
    codes = np.unique(arr[:, 0] * n + arr[:, 1])  # sorted, without duplicates (1-D unique is fast)
    return np.stack([codes // n, codes % n], axis=1)


class ObstructionGraph:
    """The directed obstruction graph ``G^s`` of one scene: ``n`` objects and the edges
    ``(i, j)`` for which object ``i`` obstructs object ``j``."""

    def __init__(self, n: int, edges: Iterable = ()):
        self.n = integer("n", n, low=0, unit="number of objects")
        self.edges = as_edge_array(edges, self.n)

    @classmethod
    def from_adjacency(cls, adjacency) -> "ObstructionGraph":
        adj = np.asarray(adjacency, dtype=bool)
        if adj.ndim != 2 or adj.shape[0] != adj.shape[1]:
            raise ValueError(f"adjacency must be a square matrix, got shape {adj.shape}")
        return cls(adj.shape[0], np.argwhere(adj))

    @property
    def adjacency(self) -> np.ndarray:
        """The c2 function as an ``(n, n)`` boolean matrix (the diagonal is always False)."""
        adj = np.zeros((self.n, self.n), dtype=bool)
        adj[self.edges[:, 0], self.edges[:, 1]] = True
        return adj

    def to_networkx(self) -> nx.DiGraph:
        graph = nx.DiGraph()
        graph.add_nodes_from(range(self.n))
        graph.add_edges_from(map(tuple, self.edges.tolist()))
        return graph

    def cycles(self, max_length: int | None = None) -> list[list[int]]:
        """Every elementary cycle (networkx), each as the list of its vertices, shortest first."""
        found = nx.simple_cycles(self.to_networkx(), length_bound=max_length)
        return sorted((list(c) for c in found), key=lambda c: (len(c), sorted(c)))

    def two_cycles(self) -> list[tuple[int, int]]:
        """Pairs ``(a, b)``, ``a < b``, that obstruct each other."""
        adj = self.adjacency
        a, b = np.nonzero(np.triu(adj & adj.T, 1))
        return list(zip(a.tolist(), b.tolist()))

    def strongly_connected_components(self) -> list[set[int]]:
        """The components of mutually obstructing objects; a component of two or more objects
        contains a cycle, and no object of it can be lifted without moving another one of it."""
        comps = nx.strongly_connected_components(self.to_networkx())
        return sorted((set(c) for c in comps), key=lambda c: (-len(c), min(c)))

    def edges_in_cycles(self) -> np.ndarray:
        """A boolean per edge: is the edge on some cycle (both ends in one strong component)?"""
        label = np.empty(self.n, dtype=np.int64)
        for k, comp in enumerate(nx.strongly_connected_components(self.to_networkx())):
            label[list(comp)] = k
        return label[self.edges[:, 0]] == label[self.edges[:, 1]] if len(self.edges) else np.zeros(0, bool)

    def must_clear_before(self, target: int) -> set[int]:
        """Every object that obstructs ``target`` directly or through others: what must be
        moved before ``target`` can be lifted undisturbed (the recursion of thesis 1.1.1)."""
        if not 0 <= target < self.n:
            raise ValueError(f"target must be an object index in [0, {self.n}), got {target!r}")
        return set(nx.ancestors(self.to_networkx(), target))

    def relabel(self, permutation) -> "ObstructionGraph":
        """The same graph with object ``i`` renamed ``permutation[i]``."""
        perm = np.asarray(permutation, dtype=np.int64)
        if sorted(perm.tolist()) != list(range(self.n)):
            raise ValueError(f"permutation must be a permutation of range({self.n})")
        return ObstructionGraph(self.n, perm[self.edges] if len(self.edges) else ())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ObstructionGraph) and self.n == other.n and np.array_equal(self.edges, other.edges)

    def __repr__(self) -> str:
        return f"ObstructionGraph(n={self.n}, edges={self.edges.tolist()})"


def c4_from_c2(graph: ObstructionGraph) -> dict[tuple[int, int], tuple[bool, bool]]:
    """c4: for every unordered pair ``a < b`` the couple ``(c2(a, b), c2(b, a))``."""
    adj = graph.adjacency
    return {(a, b): (bool(adj[a, b]), bool(adj[b, a])) for a in range(graph.n) for b in range(a + 1, graph.n)}


def c2_from_c4(n: int, c4: dict[tuple[int, int], tuple[bool, bool]]) -> ObstructionGraph:
    """The inverse of :func:`c4_from_c2`: no information is lost either way."""
    edges = []
    for (a, b), (forward, backward) in c4.items():
        if not a < b:
            raise ValueError(f"c4 keys must be pairs (a, b) with a < b, got {(a, b)}")
        if forward:
            edges.append((a, b))
        if backward:
            edges.append((b, a))
    return ObstructionGraph(n, edges)


def c4_class(pair: tuple[bool, bool]) -> str:
    """The name of a c4 value, one of :data:`C4_CLASSES`."""
    return C4_CLASSES[int(pair[0]) + 2 * int(pair[1])]


def c3_from_c2(graph: ObstructionGraph, two_cycle: TwoCyclePolicy = "raise") -> dict[tuple[int, int], str]:
    """c3 (VMRN's three classes) for every unordered pair ``a < b``.

    A 2-cycle has no c3 label: ``two_cycle`` says what to do with one -- ``"raise"`` (default,
    a ``ValueError``), or the class to write in its place, losing one of the two obstructions
    (or both).
    """
    if two_cycle != "raise" and two_cycle not in C3_CLASSES:
        raise ValueError(f"two_cycle must be 'raise' or one of {', '.join(C3_CLASSES)}; got {two_cycle!r}")
    out = {}
    for (a, b), (forward, backward) in c4_from_c2(graph).items():
        if forward and backward:
            if two_cycle == "raise":
                raise ValueError(f"objects {a} and {b} obstruct each other (a 2-cycle), which c3 cannot encode")
            out[(a, b)] = two_cycle
        elif forward:
            out[(a, b)] = "a_obstructs_b"
        elif backward:
            out[(a, b)] = "b_obstructs_a"
        else:
            out[(a, b)] = "no_relationship"
    return out


def c2_from_c3(n: int, c3: dict[tuple[int, int], str]) -> ObstructionGraph:
    """The graph a c3 labelling describes (never with a 2-cycle)."""
    edges = []
    for (a, b), label in c3.items():
        if label == "a_obstructs_b":
            edges.append((a, b))
        elif label == "b_obstructs_a":
            edges.append((b, a))
        elif label != "no_relationship":
            raise ValueError(f"c3 labels must be one of {', '.join(C3_CLASSES)}; got {label!r}")
    return ObstructionGraph(n, edges)


def count_labellings(n: int) -> dict[str, int]:
    """How many functions of each type exist on a scene of ``n`` objects (exact integers).

    c2 assigns one of 2 classes to each of the n(n-1) ordered pairs; c4 one of 4 to each of the
    n(n-1)/2 unordered pairs (the same number: it is a bijection); c3 one of 3 to each unordered
    pair -- fewer, so c3 cannot represent every scene.
    """
    integer("n", n, low=0)
    pairs = n * (n - 1) // 2
    return {"c2": 2 ** (2 * pairs), "c4": 4**pairs, "c3": 3**pairs}


def enumerate_labellings(n: int) -> dict[str, int]:
    """Brute-force check of :func:`count_labellings` for small ``n``: enumerate every directed
    graph on ``n`` objects, map each to c4 and to c3, and count the distinct images."""
    if n > 4:
        raise ValueError(f"n must be at most 4 for enumeration (2^(n(n-1)) graphs), got {n}")
    ordered = [(a, b) for a in range(n) for b in range(n) if a != b]
    c4_images, c3_images, representable = set(), set(), 0
    for mask in range(2 ** len(ordered)):
        graph = ObstructionGraph(n, [e for k, e in enumerate(ordered) if mask >> k & 1])
        c4_images.add(tuple(sorted(c4_from_c2(graph).items())))
        if not graph.two_cycles():
            representable += 1
            c3_images.add(tuple(sorted(c3_from_c2(graph).items())))
    return {"c2": 2 ** len(ordered), "c4": len(c4_images), "c3": len(c3_images), "c2_without_2_cycles": representable}
