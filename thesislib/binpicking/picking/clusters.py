"""Which episodes of notebook 09 belong together: the targets of one scene share its pile, so
every interval resamples a scene's episodes whole (numpy only, for the summaries too)."""

from __future__ import annotations

import numpy as np


def scene_clusters(episodes: list[dict]) -> np.ndarray:
    """One integer per episode naming its scene, by family and seed (the scenes of two families
    share their seeds), numbered in order of first appearance; an episode without a seed is a
    scene of its own."""
    codes: dict = {}
    return np.array([codes.setdefault((e.get("family"), e.get("seed", ("alone", k))), len(codes))
                     for k, e in enumerate(episodes)], dtype=np.int64)


def cluster_members(clusters, episodes: int) -> list[np.ndarray]:
    """The episodes of each cluster (``clusters``: one label per episode, e.g. its scene's seed), in
    order of first appearance; ``None``: every episode its own cluster."""
    if clusters is None:
        return [np.array([e]) for e in range(episodes)]
    labels = np.asarray(clusters).reshape(-1)
    if len(labels) != episodes:
        raise ValueError(f"clusters must hold one label per episode ({episodes}), got {len(labels)}")
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))
    return [np.flatnonzero(rank[inverse] == c) for c in range(len(first))]
