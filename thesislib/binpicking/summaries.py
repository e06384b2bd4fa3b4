"""The closing summary of notebook 09, computed from its metrics alone, worded from the verdicts
(:func:`thesislib.claims.in_words`): no line ranks policies or models by their means;
``tests/test_summaries.py`` feeds it inconclusive comparisons."""

from __future__ import annotations

from statistics import mean

from ..claims import in_words
from ..stats import Comparison
from .policies import LEARNED, POLICY_NAMES

PRIMARY = "gn_vs_baseline_success"  # the claim's primary comparison; the others are one family


def _said(cmp: dict, key: str, first: str, second: str) -> str:
    return in_words(Comparison.from_dict(cmp[key]), first, second, "success rate") if key in cmp else "not run"


def picking_order(metrics: dict, params: dict, skipped: int = 0) -> list[str]:
    """Notebook 09: what clearing by a graph buys, GN against baseline (the primary comparison), the
    learned policies against the oracle, the depth rule."""
    pol, cmp = metrics["policies"], metrics["comparisons"]
    families = sorted({e["family"] for e in metrics["episodes"]})
    learned = [p for p in pol if p.removesuffix("_closed") in LEARNED]
    lines = [f"- {len(metrics['episodes'])} episodes per policy over {', '.join(families)} (the first "
             f"{params['n_scenes']} test scenes per family, one target each; {skipped} skipped without an obstructed "
             f"object), {params['model_runs']} trained model(s) per learned policy."]
    if "oracle" in pol and "direct" in pol:
        lines.append(f"- Lifting the target at once succeeds in {pol['direct']['success']:.0%} of the episodes, clearing what "
                     f"the ground truth says first in {pol['oracle']['success']:.0%}: "
                     f"{_said(cmp, 'oracle_vs_direct_success', 'clearing by the true graph', 'lifting at once')}."
                     + (f" Against as many random removals: "
                        f"{_said(cmp, 'oracle_vs_random_success', 'the true graph', 'random removals')}."
                        if "random" in pol else ""))
    if "gn" in pol and "baseline" in pol:
        f1 = {kind: mean(m["test_f1_pred_boxes"] for fam in metrics["models"].values() for m in fam[kind])
              for kind in LEARNED}
        lines.append(f"- The claim's primary comparison, open-loop picking: {_said(cmp, PRIMARY, 'the GN', 'the baseline')} "
                     f"(success {pol['gn']['success']:.0%} and {pol['baseline']['success']:.0%}; notebook 03's mean test "
                     f"F1 of these runs with the detector's boxes {f1['gn']:.3f} and {f1['baseline']:.3f}, means only)."
                     + (f" Closed-loop: {_said(cmp, 'gn_closed_vs_baseline_closed_success', 'the GN', 'the baseline')}."
                        if "gn_closed" in pol and "baseline_closed" in pol else ""))
    for p in learned:
        if "oracle" in pol:
            lines.append(f"- {POLICY_NAMES[p]}: {pol[p]['success']:.0%} success against the oracle's "
                         f"{pol['oracle']['success']:.0%}, {pol[p]['removed']:.1f} objects removed per episode "
                         f"({pol[p]['unnecessary']:.1f} unnecessary) against {pol['oracle']['removed']:.1f}; no detection "
                         f"was the target in {pol[p]['target_missed']:.0%} of its episodes.")
    if "depth" in pol:
        lines.append(f"- The depth rule, with the simulator's exact geometry and no learning: {pol['depth']['success']:.0%}, "
                     f"{pol['depth']['removed']:.1f} objects removed ({pol['depth']['unnecessary']:.1f} unnecessary); "
                     f"{_said(cmp, 'gn_vs_depth_success', 'the GN (open-loop)', 'the depth rule')}.")
    lines.append(f"- The {len(cmp) - (PRIMARY in cmp)} other comparisons are one family, each interval at the Bonferroni "
                 "level, so that their verdicts hold together.")
    return lines
