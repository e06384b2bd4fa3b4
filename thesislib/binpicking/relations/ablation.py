"""The 2^3 ablation of the graph network (thesis Section 3.6): its variants, their names and the
main effects of its three factors."""

from __future__ import annotations

import itertools

import numpy as np

from ...stats import Comparison, compare_f1, family_confidence
from ..summaries import ALL_PAIRS

# (edge box, box embeddings, message passing): the thesis's recommended ablation, Section 3.6
ABLATION = tuple(itertools.product(("intersection", "union"), (True, False), (True, False)))
FACTORS = ("edge box B∩m (vs B∪)", "box embeddings", "message passing")


def ablation_key(edge_box: str, embeddings: bool, message_passing: bool) -> str:
    """``"B∩m+emb+mp"``-style names: the edge box, then ``emb`` / ``no-emb``, ``mp`` / ``no-mp``."""
    return "+".join(("B∩m" if edge_box == "intersection" else "B∪", "emb" if embeddings else "no-emb",
                     "mp" if message_passing else "no-mp"))


def main_effects(counts: dict[str, np.ndarray], confidence: float = 0.95) -> dict[str, Comparison]:
    """The three main effects of the 2^3 ablation from the per-scene counts of each variant,
    ``{ablation_key: (seeds, scenes, 3)}``: for each factor, the four variants with it on against
    the four with it off (the same other factors, the same seeds), each arm's score the mean of its
    variants' data-set F1s, so the effect is the factor's effect averaged over the other two.
    ``confidence``: each interval's level (the three effects are one family: Bonferroni)."""
    effects = {}
    for f, name in enumerate(FACTORS):
        on = [v for v in ABLATION if v[f] == ("intersection" if f == 0 else True)]
        flip = lambda v: tuple((("union" if x == "intersection" else "intersection") if f == 0 else not x) if i == f else x
                               for i, x in enumerate(v))
        arm = lambda variants: np.stack([counts[ablation_key(*v)] for v in variants], axis=2)
        effects[name] = compare_f1(arm(on), arm([flip(v) for v in on]), confidence=confidence)
    return effects


ABLATION_VARIANTS = tuple((v, None) for v in ABLATION) + ((("union", True, True), "all"),)


def ablation_name(variant: tuple, pair_set: str | None) -> str:
    return ablation_key(*variant) + (" (all pairs)" if pair_set == "all" else "")


def ablation_metrics(scores: dict, outputs: dict, runs: int) -> tuple[dict, dict]:
    """The ablation's rows, ``{name: {val/test F1, test AP, seconds per run}}``, and the per-scene
    ground-truth-box counts ``{name: (runs, scenes, 3)}``, from ``{(variant, pair_set, k): ...}``."""
    rows, counts = {}, {}
    for variant, pair_set in ABLATION_VARIANTS:
        name = ablation_name(variant, pair_set)
        s = [scores[(variant, pair_set, k)]["gt"] for k in range(runs)]
        counts[name] = np.stack([x["counts"] for x in s])
        rows[name] = {"val_gt_boxes": [x["val_f1"] for x in s], "test_gt_boxes": [x["test_f1"] for x in s],
                      "test_ap_gt_boxes": [x["test_ap"] for x in s],
                      "seconds": [round(outputs[(variant, pair_set, k)]["seconds"], 1) for k in range(runs)]}
    return rows, counts


def ablation_effects(counts: dict) -> dict:
    """The three main effects (one family: Bonferroni) and the union box on all pairs against the
    union box on the B∩m pairs (95 %)."""
    effects = {name: c.as_dict() for name, c in
               main_effects(counts, confidence=family_confidence(len(FACTORS))).items()}
    effects[ALL_PAIRS] = compare_f1(counts["B∪+emb+mp (all pairs)"],
                                                                   counts["B∪+emb+mp"]).as_dict()
    return effects
