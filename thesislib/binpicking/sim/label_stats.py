"""Statistics of a data set of simulated scenes, and re-thresholding of its labels."""

from __future__ import annotations

import numpy as np

from ...graphs import ObstructionGraph
from ...style import markdown_table


def relabel(occlusion_pixels: np.ndarray, min_pixels: int, depth_gap: np.ndarray | None = None,
            min_gap_m: float = 0.0) -> np.ndarray:
    """Edges from stored per-pair counts: at least ``min_pixels`` occluding pixels (and, if given,
    a mean depth gap of at least ``min_gap_m``)."""
    keep = occlusion_pixels >= max(1, min_pixels)
    if depth_gap is not None:
        keep &= depth_gap >= min_gap_m
    return np.argwhere(keep).astype(np.int64).reshape(-1, 2)


def label_statistics(scenes: list[dict]) -> dict:
    """Counts of Section 3.2's quantities over scenes given as ``BinSceneDataset.scene_arrays``."""
    n_obj = np.array([len(s["boxes"]) for s in scenes])
    n_edges = np.array([len(s["edges"]) for s in scenes])
    pairs = int((n_obj * (n_obj - 1)).sum())
    tags = [s["tags"] for s in scenes]
    edge_tags = lambda key: np.concatenate([np.asarray(t[key], dtype=float) for t in tags]) if n_edges.sum() else np.zeros(0)
    covered = edge_tags("occluded_boundary_fraction")
    return {
        "scenes": len(scenes),
        "objects_per_scene": {"mean": float(n_obj.mean()), "min": int(n_obj.min()), "max": int(n_obj.max())},
        "edges_per_scene": {"mean": float(n_edges.mean()), "min": int(n_edges.min()), "max": int(n_edges.max())},
        "class_imbalance": float((pairs - n_edges.sum()) / n_edges.sum()) if n_edges.sum() else None,
        "scenes_with_two_cycle": float(np.mean([len(t["two_cycle_pairs"]) > 0 for t in tags])),
        "scenes_with_longer_cycle": float(np.mean([t["has_longer_cycle"] for t in tags])),
        "edges_in_two_cycle": float(edge_tags("edge_in_two_cycle").mean()) if len(covered) else 0.0,
        "edges_with_occluded_boundary": float((covered > 0).mean()) if len(covered) else 0.0,
        "edges_with_boundary_over_half_covered": float((covered > 0.5).mean()) if len(covered) else 0.0,
        "edges_thesis_occluded_pattern": float(edge_tags("occluded_boundary_thesis_pattern").mean()) if len(covered) else 0.0,
        "edges_small_overlap": float(edge_tags("small_overlap").mean()) if len(covered) else 0.0,
    }


def threshold_sweep(scenes: list[dict], min_pixels_values) -> dict:
    """How the edge count, the class imbalance and the 2-cycles change with the pixel threshold."""
    out = {"min_pixels": [], "edges_per_scene": [], "class_imbalance": [], "scenes_with_two_cycle": [],
           "scenes_with_longer_cycle": []}
    for thr in min_pixels_values:
        edges = [relabel(s["occlusion_pixels"], int(thr)) for s in scenes]
        n = np.array([len(s["boxes"]) for s in scenes])
        e = np.array([len(x) for x in edges])
        graphs = [ObstructionGraph(int(k), x) for k, x in zip(n, edges)]
        out["min_pixels"].append(int(thr))
        out["edges_per_scene"].append(float(e.mean()))
        out["class_imbalance"].append(float(((n * (n - 1)).sum() - e.sum()) / e.sum()) if e.sum() else None)
        out["scenes_with_two_cycle"].append(float(np.mean([bool(g.two_cycles()) for g in graphs])))
        out["scenes_with_longer_cycle"].append(float(np.mean([any(len(c) >= 3 for c in g.cycles()) for g in graphs])))
    return out


def find_examples(scenes: list[dict]) -> dict:
    """Indices of scenes (and edges) that show each hard case best, for the figures:
    ``typical`` (most edges among the first scenes), ``cycles`` (2-cycle and a longer cycle if
    any), ``occluded_boundary`` (the edge whose overlap a third object covers most) and
    ``small_overlap`` (the edge with the fewest occluding pixels)."""
    out = {"typical": None, "cycles": None, "occluded_boundary": None, "small_overlap": None}
    if not scenes:
        return out
    out["typical"] = int(np.argmax([min(len(s["edges"]), 6) - 0.01 * k for k, s in enumerate(scenes[:20])]))
    score = [(len(s["tags"]["two_cycle_pairs"]) > 0) * 2 + s["tags"]["has_longer_cycle"] for s in scenes]
    if max(score) > 0:
        out["cycles"] = int(np.argmax(score))
    best = (0.0, None)
    small = (np.inf, None)
    for k, s in enumerate(scenes):
        for e, (frac, tiny) in enumerate(zip(s["tags"]["occluded_boundary_fraction"], s["tags"]["small_overlap"])):
            if frac > best[0]:
                best = (frac, (k, e))
            i, j = s["edges"][e]
            if tiny and s["occlusion_pixels"][i, j] < small[0]:
                small = (s["occlusion_pixels"][i, j], (k, e))
    out["occluded_boundary"], out["small_overlap"] = best[1], small[1]
    return out


# the rows of notebook 02's table of :func:`label_statistics`, in order: each quantity's label
STATISTICS_LABELS = {
    "objects_per_scene": "objects per scene (mean)",
    "edges_per_scene": "edges per scene (mean)",
    "class_imbalance": "class imbalance (non-obstructing pairs per obstructing one)",
    "scenes_with_two_cycle": "scenes with a 2-cycle",
    "scenes_with_longer_cycle": "scenes with a longer cycle",
    "edges_in_two_cycle": "edges in a 2-cycle",
    "edges_with_occluded_boundary": "edges whose overlap a third object covers (any part)",
    "edges_with_boundary_over_half_covered": "... more than half of it",
    "edges_thesis_occluded_pattern": "edges (a, b) with some c obstructing both",
    "edges_small_overlap": "edges with a small overlap",
}


def format_statistic(value) -> str:
    """One cell of the statistics table: a summary's mean (``{"mean": ..., "min": ..., "max": ...}``)
    with two decimals, a fraction (at most 1) as a percentage with one, a larger number (a class
    imbalance) with one, ``"—"`` for ``None`` (no edge at all)."""
    if isinstance(value, dict):
        return f"{value['mean']:.2f}"
    if value is None:
        return "—"
    return f"{100 * value:.1f} %" if value <= 1 else f"{value:.1f}"


def statistics_table(stats: dict[str, dict]) -> str:
    """The Markdown table of :func:`label_statistics` of each family (``{"bin": ..., "table": ...}``):
    a row per quantity of :data:`STATISTICS_LABELS`, a column per family in the order of ``stats``."""
    rows = [[label] + [format_statistic(stats[family][key]) for family in stats]
            for key, label in STATISTICS_LABELS.items()]
    return markdown_table(["quantity", *stats], rows)
