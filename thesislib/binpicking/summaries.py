"""The closing summaries of notebooks 03 and 09, computed from their metrics alone, worded from the
verdicts (:func:`thesislib.claims.in_words`): no line ranks policies or models by their means;
``tests/test_summaries.py`` feeds them inconclusive comparisons."""

from __future__ import annotations

from statistics import mean

import numpy as np

from ..claims import in_words
from ..stats import Comparison
from .picking.clusters import scene_clusters
from .picking.policies import LEARNED, POLICY_NAMES, learned_model

PRIMARY = "gn_budget_vs_baseline_budget_success_found"  # notebook 09's primary (chapters.PICKING_PRIMARY)
ALL_PAIRS = "union on all pairs vs on the B∩m pairs"  # notebook 03's ablation row beside its main effects  # the claim's primary comparison; the others are one family


def _said(cmp: dict, key: str, first: str, second: str) -> str:
    return in_words(Comparison.from_dict(cmp[key]), first, second, "success rate") if key in cmp else "not run"


def picking_order(metrics: dict, params: dict, skipped: int = 0) -> list[str]:
    """Notebook 09: what clearing by a graph buys, GN against baseline (the primary comparison), the
    learned policies against the oracle, the depth rule."""
    pol, cmp = metrics["policies"], metrics["comparisons"]
    families = sorted({e["family"] for e in metrics["episodes"]})
    learned = [p for p in pol if learned_model(p)]
    scenes = len(set(scene_clusters(metrics["episodes"]).tolist()))
    cycles = sum(bool(e.get("cycle")) for e in metrics["episodes"])
    lines = [f"- {len(metrics['episodes'])} episodes per policy over {', '.join(families)}: the first "
             f"{params['n_scenes']} test scenes per family, up to {params.get('targets_per_scene', 1)} target(s) "
             f"each, {scenes} scenes played ({skipped} skipped without an obstructed object), every interval "
             f"keeping a scene's targets together; {cycles} target(s) on a cycle; {params['model_runs']} trained "
             "model(s) per learned policy."]
    if "oracle" in pol and "direct" in pol:
        lines.append(f"- Lifting the target at once succeeds in {pol['direct']['success']:.0%} of the episodes, clearing what "
                     f"the ground truth says first in {pol['oracle']['success']:.0%}: "
                     f"{_said(cmp, 'oracle_vs_direct_success', 'clearing by the true graph', 'lifting at once')}."
                     + (f" Against as many random removals: "
                        f"{_said(cmp, 'oracle_vs_random_success', 'the true graph', 'random removals')}."
                        if "random" in pol else ""))
    if "gn_budget" in pol and "baseline_budget" in pol:
        found = cmp.get(PRIMARY, {}).get("episodes")
        lines.append(
            "- The claim's primary comparison, open-loop picking at the oracle's budget (each model removes its k "
            "likeliest ancestors of the target, k the oracle's removals), on the "
            + (f"{found} episodes whose target the detector found: " if found is not None else "episodes whose target "
               "the detector found: ")
            + (f"{_said(cmp, PRIMARY, 'the GN', 'the baseline')}" if found != 0 else "nothing to compare")
            + "; on every episode: "
            + f"{_said(cmp, 'gn_budget_vs_baseline_budget_success', 'the GN', 'the baseline')} (success "
            f"{pol['gn_budget']['success']:.0%} and {pol['baseline_budget']['success']:.0%}, "
            f"{pol['gn_budget']['removed']:.2f} and {pol['baseline_budget']['removed']:.2f} objects removed per episode)"
            + _shortfall(metrics.get("budget_shortfall", {})) + ".")
    if "gn" in pol and "baseline" in pol:
        f1 = {kind: mean(m["test_f1_pred_boxes"] for fam in metrics["models"].values() for m in fam[kind])
              for kind in LEARNED}
        matching = metrics.get("matching", {})
        removals = {kind: mean(x for m in matching.values() for x in m[f"{kind}_removals"])
                    for kind in ("gn", "baseline", "matched")} if matching else None
        matched = ""
        if "baseline_matched" in pol:
            matched = (
                f"Open-loop picking at matched removals (the primary until 9c7ab73): "
                f"{_said(cmp, 'gn_vs_baseline_matched_success', 'the GN', 'the baseline')} (success "
                f"{pol['gn']['success']:.0%} and {pol['baseline_matched']['success']:.0%}, {pol['gn']['removed']:.2f} "
                f"and {pol['baseline_matched']['removed']:.2f} objects removed per test episode"
                + (f"; on the validation scenes the GN's plans remove {removals['gn']:.2f} objects, the baseline's "
                   f"{removals['baseline']:.2f} at its F1 threshold and {removals['matched']:.2f} at the matched one"
                   if removals else "") + "). ")
        lines.append(
            "- " + matched
            + f"At each model's F1 threshold: {_said(cmp, 'gn_vs_baseline_success', 'the GN', 'the baseline')} "
            f"(success {pol['gn']['success']:.0%} and {pol['baseline']['success']:.0%}, {pol['gn']['removed']:.2f} and "
            f"{pol['baseline']['removed']:.2f} objects removed; notebook 03's mean test F1 of these runs with the "
            f"detector's boxes {f1['gn']:.3f} and {f1['baseline']:.3f}, means only)."
            + (f" Closed-loop: {_said(cmp, 'gn_closed_vs_baseline_closed_success', 'the GN', 'the baseline')}."
               if "gn_closed" in pol and "baseline_closed" in pol else ""))
    for p in learned:
        if "oracle" in pol:
            lines.append(f"- {POLICY_NAMES[p]}: {pol[p]['success']:.0%} success against the oracle's "
                         f"{pol['oracle']['success']:.0%}, {pol[p]['removed']:.1f} objects removed per episode "
                         f"({pol[p]['unnecessary']:.1f} unnecessary) against {pol['oracle']['removed']:.1f}; no detection "
                         f"was the target in {pol[p]['target_missed']:.0%} of its episodes.")
    groups = metrics.get("by_group", {})
    outside, inside = groups.get("a mover outside the visual graph"), groups.get("every mover in the visual graph")
    if outside and inside and outside["episodes"] and inside["episodes"] and "oracle" in pol:
        rate = lambda g, p: f"{g[p]['success']['value']:.0%}" if p in g else "—"
        lines.append(
            f"- Why the true graph is not a ceiling: in {outside['episodes']} episode(s), lifting the target at once "
            "moves an object that the visual graph does not put before it (it touches the target or rests on it "
            f"without hiding any of it from the camera). There the oracle succeeds in {rate(outside, 'oracle')} and the depth rule in "
            f"{rate(outside, 'depth')}; in the other {inside['episodes']}, {rate(inside, 'oracle')} and "
            f"{rate(inside, 'depth')} (means, intervals in the table by group).")
    if "depth" in pol:
        lines.append(f"- The depth rule, with the simulator's exact geometry and no learning: {pol['depth']['success']:.0%}, "
                     f"{pol['depth']['removed']:.1f} objects removed ({pol['depth']['unnecessary']:.1f} unnecessary); "
                     f"{_said(cmp, 'gn_vs_depth_success', 'the GN (open-loop)', 'the depth rule')}; "
                     f"{_said(cmp, 'oracle_vs_depth_success', 'the true graph', 'the depth rule')}.")
    if dose := metrics.get("dose_response"):
        lines.append(_dose_line(dose))
    lines.append(f"- The {len(cmp) - (PRIMARY in cmp)} other comparisons are one family, each interval at the Bonferroni "
                 "level, so that their verdicts hold together.")
    return lines


def _shortfall(short: dict) -> str:
    """How often each budget policy removed fewer than the oracle's budget (too few candidates)."""
    names = {"gn_budget": "GN", "baseline_budget": "baseline"}
    said = [f"the {names.get(p, p)}'s plans in {s['share']:.0%}" for p, s in short.items() if s["share"] is not None]
    return ("; fewer candidates than the budget: " + ", ".join(said) + " of their found-target episodes") if said else ""


def _dose_line(dose: dict) -> str:
    """The dose–response at its highest rate: each kind of error's F1 and success against the
    oracle's, worded from its comparison."""
    top = dose["rates"][-1]
    at = {k: next(r for r in dose[k] if r["rate"] == top) for k in ("near_fn", "near_fp", "far_fn", "far_fp")}
    said = lambda k: (f"F1 {at[k]['f1']:.2f}, success {at[k]['success']['value']:.0%} "
                      + ("(no plan changed, by construction)" if k.startswith("far") and not at[k]["plan_changed"]
                         else f"({at[k]['vs_oracle']['effect']:+.2f} against the oracle's, "
                              f"{at[k]['vs_oracle']['verdict']})"))
    return (f"- Errors injected into the true graph at rate {top:g} per true edge, on the same {dose['episodes']} "
            f"episodes (the oracle {dose['oracle']['success']['value']:.0%}): missed edges near the target "
            f"{said('near_fn')}, invented ones {said('near_fp')}, {at['near_fp']['removed']['value']:.2f} objects "
            f"removed; far from it, missed {said('far_fn')} and invented {said('far_fp')}. Each far error costs F1 as "
            "a near one does, and none can change a plan (by construction): that part of an F1 difference says "
            "nothing about picking. The invented edges fall anywhere among the absent pairs, so these rows say where "
            "an error must lie to cost a pick, not how a real model's errors cost.")


def _stated(c: dict | None) -> str:
    if c is None:
        return "undefined (no edge in the test scenes)"
    return f"{c['effect']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}], {c['verdict']}"


def _gap_line(family: str, arm: str, g: dict, ceiling: float, gt_box_f1: float) -> str:
    """Where one arm's F1 goes from ground-truth to detector boxes, each step with its loss, and what
    the step after the misses says of the two targets: half of ``gt_box_f1`` (the ground-truth-trained
    GN's F1 with ground-truth boxes, whatever the arm) and 60 % of the ``ceiling``."""
    f1 = {step: s["f1"] for step, s in g["steps"].items()}
    loss = lambda step: f"{f1[step]:.3f} ({_stated(g['comparisons'][step])})"
    half, of_ceiling, formula = f1["misses_removed"] / max(1e-9, gt_box_f1), f1["misses_removed"] / max(1e-9, ceiling), \
        g["transfer"]["share_of_ceiling"]
    return (f"- `{family}`, `{arm}`, where the F1 goes: {f1['gt']:.3f} with ground-truth boxes; the detector's misses "
            f"alone take it to {loss('misses_removed')}; predicted again without the missed neighbours "
            f"{loss('found_objects')}; on the detector's boxes of the found objects {loss('found_detections')}; with the "
            f"boxes assigned to no object too {loss('detections')} (each: the F1, and the loss from the step before). "
            f"A perfect transfer to the detector's boxes would keep {half:.0%} of the ground-truth-trained GN's "
            f"{gt_box_f1:.3f} with ground-truth boxes, so half of it "
            + ("is within reach of a better transfer to the detector's boxes, without a better detector"
               if half >= 0.5 else "needs a detector that finds more objects or a better module, not a better "
               "transfer alone")
            + f"; and {of_ceiling:.0%} of the ceiling (the formula from the module's precision and recall with "
            f"ground-truth boxes: {formula:.0%}), so 60 % of it "
            + ("is within reach" if of_ceiling >= 0.6 else "needs a better module on ground-truth boxes") + ".")


def _graph_threshold_line(family: str, g: dict) -> str:
    """Where the relationship modules receive the detector's boxes from: the chosen score threshold,
    and both rules' thresholds with the GN's end-to-end F1 on validation (the choice) and on test,
    and the obstructed recall on test."""
    at = lambda e: (f"{e['threshold']:g} (end-to-end F1 {e['val_end_to_end_f1']:.3f} on validation, "
                    f"{e['end_to_end_f1']:.3f} on test; obstructed recall "
                    + ("—" if e["obstructed_recall"] is None else f"{e['obstructed_recall']:.0%}") + ")")
    how = {"end_to_end": "the best end-to-end F1 of the GN on validation", "box_f1": "the best box F1 on held-out "
           "training scenes", "given": "given"}[g["chosen"]]
    return (f"- `{family}`: the relationship modules receive the detector's boxes from score {g['threshold']:g} "
            f"({how}); by end-to-end F1 {at(g['end_to_end'])}, by box F1 {at(g['box_f1'])}.")


def _scale_line(family: str, curves: list[dict]) -> str:
    """What the GN's learning curves say of scale: its training and validation F1 (ground-truth
    boxes, means over runs) at the first checkpoint after the start and at the end. A validation F1
    that stays while the training F1 climbs says the runs are limited by their scenes, not by their
    iterations."""
    at = lambda key, k: float(np.mean([c[key][k] for c in curves]))
    first, last = (1, -1) if len(curves[0]["iterations"]) > 2 else (0, -1)
    its = curves[0]["iterations"]
    return (f"- `{family}`, the GN's learning curves: from iteration {its[first]} to {its[last]} its training F1 went "
            f"{at('train', first):.3f} → {at('train', last):.3f} and its validation F1 with ground-truth boxes "
            f"{at('val_gt_boxes', first):.3f} → {at('val_gt_boxes', last):.3f} (means over runs, threshold 0.5).")


def _fold_line(metrics: dict) -> str | None:
    """The cross-fitting detectors against the headline one on the same held-out scenes: a measured
    point of what fewer scenes and iterations cost the detector."""
    folds, headline = metrics.get("fold_detectors") or {}, metrics["detector"]["rgb"]
    if not folds:
        return None
    aps = ", ".join(f"{info['held_out_ap']:.3f}" for info in folds.values())
    info = next(iter(folds.values()))
    return (f"- The fold detectors ({info['iterations']} batches on {info['training_scenes']} scenes each) reach a "
            f"held-out AP of {aps}, the headline detector ({headline['iterations']} batches on "
            f"{headline['training_scenes']} scenes) {headline['held_out_ap']:.3f}: one measured point of what the "
            "detector's scale buys.")


def relationship_models(metrics: dict, params: dict, fragments: bool, device: str) -> list[str]:
    """Notebook 03: per family the GN against the baseline with both kinds of box and in AP, the
    detector against its targets and the ceiling it leaves, the RGB-D rows, the ablation's main
    effects and the prediction times, each comparison with its interval and verdict."""
    mean_of = lambda family, kind, s: float(np.mean(metrics["f1"][family][kind][s]))
    lines = []
    for family, c in metrics["comparisons"].items():
        f1 = metrics["f1"][family]
        ap = lambda kind: "—" if None in f1[kind]["test_ap_gt_boxes"] else f"{mean_of(family, kind, 'test_ap_gt_boxes'):.3f}"
        lines.append(
            f"- `{family}`, test F1 with the detector's boxes: {mean_of(family, 'gn', 'test_pred_boxes'):.3f} (GN) against "
            f"{mean_of(family, 'baseline', 'test_pred_boxes'):.3f} (baseline), all-positive "
            f"{metrics['trivial'][family]['pred']['all_positive']['f1']:.3f}; GN − baseline {_stated(c['f1_pred_boxes'])}. "
            f"With ground-truth boxes {mean_of(family, 'gn', 'test_gt_boxes'):.3f} against "
            f"{mean_of(family, 'baseline', 'test_gt_boxes'):.3f}: {_stated(c['f1_gt_boxes'])}; average precision "
            f"{ap('gn')} against {ap('baseline')}: {_stated(c['ap_gt_boxes'])} ({params['runs']} run(s) per model).")
        det = metrics["detector"]["rgb"][family]
        ratio = mean_of(family, "gn", "test_pred_boxes") / max(1e-9, mean_of(family, "gn", "test_gt_boxes"))
        lines.append(
            f"- `{family}`: the detector's AP at IoU 0.5 is {det['ap50']:.3f} (target 0.75: "
            f"{'met' if det['ap50'] >= 0.75 else 'not met'}); the GN's F1 with its boxes is {ratio:.0%} of its F1 with "
            f"ground-truth boxes (target: at least half, {'met' if ratio >= 0.5 else 'not met'}), where a perfect "
            f"relationship module on the same boxes would reach {metrics['trivial'][family]['pred']['oracle']['f1']:.3f}; "
            + (f"without the fragments it would be {np.mean(f1['gn']['test_pred_boxes_no_fragments']):.3f} instead of "
               f"{mean_of(family, 'gn', 'test_pred_boxes'):.3f}." if fragments and
               round(np.mean(f1['gn']['test_pred_boxes_no_fragments']), 3) != round(mean_of(family, 'gn', 'test_pred_boxes'), 3)
               else "leaving the fragments out would not change it." if fragments
               else "fragments are not known for this source."))
        if family in metrics.get("graph_threshold", {}):
            lines.append(_graph_threshold_line(family, metrics["graph_threshold"][family]))
        if family in metrics.get("end_to_end", {}):
            e, c = metrics["end_to_end"][family], metrics["detection_trained"][family]["comparisons"]
            share = lambda x, target: "—" if x is None else f"{x:.0%} (target {target:.0%}: {'met' if x >= target else 'not met'})"
            lines.append(
                f"- `{family}`, end to end: the best arm on validation is `{e['best_arm']}`, test F1 "
                f"{e['pred_box_f1']:.3f} with the detector's boxes: {share(e['share_of_gt_box_f1'], 0.5)} of the GN's "
                f"{e['gt_box_f1']:.3f} with ground-truth boxes and {share(e['share_of_ceiling'], 0.6)} of the perfect "
                f"module's {e['ceiling']:.3f}; the detector's kept boxes find {share(e['obstructed_recall'], 0.65)} of "
                "the obstructed objects. Against the GN trained on ground truth, ln of the ratio of their F1s "
                "with the detector's boxes: trained on the cross-fitted detections instead, "
                + (_stated(c["gn_detections_vs_gt"]) if "gn_detections_vs_gt" in c else "not trained")
                + "; on both kinds of boxes, "
                + (_stated(c["gn_mix_vs_gt"]) if "gn_mix_vs_gt" in c else "not trained") + ".")
        lines.append(_scale_line(family, metrics["curves"][family]["gn"]))
        gaps = metrics.get("gap_steps", {}).get(family, {})
        for arm, g in gaps.items():  # the target's denominator: the ground-truth-trained GN with ground-truth boxes
            lines.append(_gap_line(family, arm, g, metrics["trivial"][family]["pred"]["oracle"]["f1"],
                                   gaps.get("gn/gt", g)["steps"]["gt"]["f1"]))
        if metrics["rgbd"]:
            rgbd = metrics["rgbd"][family]["gn"]
            lines.append(
                f"- `{family}`, RGB-D (beyond the thesis): detector AP {metrics['detector']['rgbd'][family]['ap50']:.3f}; "
                f"GN F1 with its boxes {np.mean(rgbd['test_pred_boxes']):.3f}, RGB-D − RGB "
                f"{rgbd['rgbd_minus_rgb']['pred']['effect']:+.3f} on the same seeds (exploratory: one detector per input, "
                "no verdict).")
    if fold := _fold_line(metrics):
        lines.append(fold)
    fx = metrics["ablation_effects"]
    factors = [name for name in fx if name != ALL_PAIRS]  # the three main effects
    said = {"agrees": "helps", "differs": "hurts"}
    lines.append(f"- Ablation on `{params['ablation_family']}` ({params['ablation_runs']} seed(s) per variant), main "
                 "effects on the test F1: " + "; ".join(
                     f"{name} {fx[name]['effect']:+.3f} [{fx[name]['low']:+.3f}, {fx[name]['high']:+.3f}], "
                     f"{said.get(fx[name]['verdict'], fx[name]['verdict'])}" for name in factors) + ".")
    timing = metrics["inference_time_vs_n"]
    fits, pairs = timing["fit"], timing["pairs_fit"]
    if all(fits.values()):
        lines.append(
            f"- From {timing['fit_from_objects']} to {max(timing['objects'])} visible objects, prediction time grows as "
            f"n^{fits['gn']['k']:.2f} for the GN and n^{fits['baseline']['k']:.2f} for the baseline; the pairs they "
            f"score grow as n^{pairs['gn']['k']:.2f} and n^{pairs['baseline']['k']:.2f}. At {max(timing['objects'])} "
            f"objects the GN takes {1e3 * timing['seconds']['gn'][-1]:.0f} ms and the baseline "
            f"{1e3 * timing['seconds']['baseline'][-1]:.0f} ms on {device}.")
    return lines
