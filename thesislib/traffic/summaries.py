"""The closing summaries of notebooks 06, 07 and 08, computed from their metrics alone.

Each function takes a notebook's ``metrics`` (as it writes them) and its resolved ``params`` and
returns the summary's lines. Comparisons are worded from their verdicts only
(:func:`thesislib.claims.in_words`), so no line names a winner that no verdict supports;
``tests/test_summaries.py`` feeds each one inconclusive comparisons to check it.
"""

from __future__ import annotations

import math
from statistics import mean

from ..claims import in_words
from ..stats import VERDICTS, Comparison
from .chapters import THESIS_PIXEL_GAIN, table_4_2_span


def _by_verdict(comparisons: dict[str, Comparison], label: str = "") -> str:
    """``"inconclusive at k = 0.00, 0.10; agrees at k = 0.40"``: which members of a family got which verdict."""
    return "; ".join(f"{v} at {label}{', '.join(k for k, c in comparisons.items() if c.verdict == v)}"
                     for v in VERDICTS if any(c.verdict == v for c in comparisons.values()))


def _counted(comparisons: dict[str, Comparison], label) -> str:
    """``"12 inconclusive; agrees: <labels>"``: how many got each verdict, naming the comparisons
    of every verdict but ``inconclusive``."""
    parts = []
    for v in VERDICTS:
        names = [label(k) for k, c in comparisons.items() if c.verdict == v]
        if names:
            parts.append(f"{len(names)} inconclusive" if v == "inconclusive" else f"{v}: {'; '.join(names)}")
    return "; ".join(parts)


def vehicle_distances(metrics: dict, params: dict) -> list[str]:
    """Notebook 06: D_d against its control arm and the no-pixel runs, the noise sweep, the extras."""
    test = {arm: mean(v) for arm, v in metrics["test_mae_m"].items()}
    cmp = {k: Comparison.from_dict(v) for k, v in metrics["comparisons"].items() if k != "pixels_vs_control_by_noise"}
    levels = {k: Comparison.from_dict(v) for k, v in metrics["comparisons"]["pixels_vs_control_by_noise"].items()}
    extras = metrics["extras"]
    closest = extras["closest_target"]
    close_pairs = [v for v in closest["closest_target_close_pairs"] if v is not None]
    n = params["runs_pixels"]
    return [
        f"- Test distance error (best validation epoch of each run): {test['pixels']:.3f} m with pixels, "
        f"{test['control']:.3f} m for the control arm and {test['no_pixel']:.3f} m for the no-pixel runs "
        f"({n}, {n} and {params['runs_no_pixel']} runs); the thesis (validation): "
        f"{table_4_2_span('pixels')} m against {table_4_2_span('no_pixel')} m.",
        f"- What the pixels add: {in_words(cmp['pixels_vs_control'], 'D_d', 'its control arm', 'm')}. Against the "
        f"no-pixel runs, as the thesis compared: {in_words(cmp['pixels_vs_no_pixel'], 'D_d', 'D_d^no-pixel', 'm')}; "
        f"the thesis's gain was {THESIS_PIXEL_GAIN:.3f} m.",
        f"- What the second stage alone adds: {in_words(cmp['control_vs_no_pixel'], 'the control', 'its no-pixel run', 'm')}.",
        f"- Under box noise from 0 to 0.4, averaged over the levels: "
        f"{in_words(cmp['pixels_vs_control_over_noise'], 'D_d', 'the control', 'm')}; level by level (Bonferroni over "
        f"{len(levels)}): {_by_verdict(levels, 'k = ')}; the pixel branch was trained at k = {params['k_noise']:g} only.",
        f"- Trained on the closest distance between the boxes, the no-pixel module's test error is "
        f"{mean(closest['closest_target']):.3f} m on all pairs"
        + (f" and {mean(close_pairs):.3f} m on pairs closer than 2 m." if close_pairs else "."),
        "- Tight boxes of the visible pixels against the thesis's corner boxes (no-pixel module, same seeds): "
        + in_words(Comparison.from_dict(extras["mask_boxes"]["mask_vs_corners"]), "tight boxes", "corner boxes", "m") + ".",
    ]


def spherical_distances(metrics: dict, params: dict, primary: str = "gap_spherical_vs_planar_extrapolated") -> list[str]:
    """Notebook 07: the arms' errors, the generalisation gaps' primary comparison and its family, the
    views against the rays-only control, and the convergence check, worded from the verdicts."""
    from .chapters import view_comparison_label

    mae = {arm: {t: mean(v) for t, v in by.items()} for arm, by in metrics["mae_m"].items()}
    every = {arm: {t: mean(v) for t, v in by.items()} for arm, by in metrics["mae_m_all_poses"].items()}
    cmp = {k: Comparison.from_dict(v) for k, v in metrics["comparisons"].items()}
    secondary = {k: c for k, c in cmp.items() if k != primary}
    shown = lambda arm, by: ", ".join(f"{t} {v:.2f} m" for t, v in by[arm].items())
    lines = ["- Test distance error trained on seen poses: " + "; ".join(f"{arm}: {shown(arm, mae)}" for arm in mae)
             + f" ({params['runs']} runs of the primary arms, {params['secondary_runs']} of the normalised and "
             "pixel-coordinate arms" + (f", {params['whole_frame_runs']} of the whole-frame arms"
                                        if params.get("whole_frame_runs") else "") + "); trained on "
             "every pose band (a third of the frames from each set): "
             + "; ".join(f"{arm}: {shown(arm, every)}" for arm in every) + "."]
    if gates := metrics.get("gates"):
        failed = [arm for arm, g in gates.items() if not g["passed"]]
        lines.append("- The gate (a view's gap is tested only where it beats rays only on seen poses, at 95 %): "
                     + ", ".join(f"{arm} {g['verdict']}" for arm, g in gates.items())
                     + (f"; {' and '.join(failed)} did not pass, so the gaps that involve "
                        f"{'it' if len(failed) == 1 else 'them'} are not tested." if failed else "; every view passed."))
    if primary in cmp:
        lines.append(f"- The claim's primary comparison, planar's generalisation gap minus the spherical view's on "
                     f"extrapolated poses: {in_words(cmp[primary], 'the spherical view’s gap', 'planar’s gap', 'm')}"
                     f" (δ = {cmp[primary].smallest_effect:g} m). This tests this architecture (an isometric sphere "
                     f"at bandwidth {params['crop_size'] // 2}, read near the identity) under our camera poses, not "
                     "the thesis's argument in general; a small gap alone is not invariance (an arm that ignores "
                     "its pixels has one too: compare the rays-only arm's gap), and the runs share part of their "
                     "training frames, so the interval covers the draw of poses only in part.")
    control = {k: c for k, c in cmp.items() if "_vs_rays_only_" in k}
    if control:
        lines.append("- Against the rays-only control (does a pixel branch help at all?): "
                     + _counted(control, view_comparison_label) + ".")
    tested = {k: c for k, c in secondary.items() if c.verdict != "exploratory"}
    lines.append(f"- The {len(tested)} secondary comparisons (one family, Bonferroni): "
                 + _counted(tested, view_comparison_label) + "."
                 + (f" {len(secondary) - len(tested)} rows of a single run are exploratory (no verdict)."
                    if len(tested) < len(secondary) else ""))
    runs = [(arm, r) for arm, by in metrics["convergence"].items() for r in by]
    improving = [f"{arm} run {r['run']}" for arm, r in runs if r.get("improving")]
    lines.append(f"- Convergence: {sum(r['late'] for _, r in runs)} of {len(runs)} runs had their best epoch in the "
                 f"last 10 % of {params['epochs']} epochs, as a cosine schedule's end makes likely; "
                 f"{len(improving)} were still improving there by more than 1 %"
                 + (f" ({', '.join(improving)}): they may not have converged." if improving else "."))
    cost = metrics["cost"]
    if "planar" in cost and "spherical" in cost:
        lines.append(f"- Cost: the spherical arm trains {cost['spherical']['seconds_per_epoch'] / cost['planar']['seconds_per_epoch']:.1f}"
                     " times as long per epoch as the planar arm.")
    return lines


ESTIMATOR_NAMES = {"distance_module": "the distance module", "module": "the distance module", "homography": "the homography",
                   "pixel_gap": "the pixel gap",
                   "oracle": "the oracle"}


def _map_excess(location: dict, name) -> str:
    """Each map's agreement beyond the exposure map's, with its interval, and what the intervals say."""
    shown = ", ".join(f"{v['excess']['value']:+.2f} [{v['excess']['low']:+.2f}, {v['excess']['high']:+.2f}] "
                      f"({name(e)})" for e, v in location.items())
    below = [name(e) for e, v in location.items() if v["excess"]["high"] is not None and v["excess"]["high"] < 0]
    above = [name(e) for e, v in location.items() if v["excess"]["low"] is not None and v["excess"]["low"] > 0]
    said = (f"; below the exposure map's for {', '.join(below)}" if below else "") + (
        f"; above it for {', '.join(above)}" if above else "")
    if all(v["excess"]["value"] is not None and v["excess"]["value"] < 0 for v in location.values()):
        said += "; no map, the oracle's included, agrees with the truth's better than the exposure map does"
    return shown + said


def close_calls(metrics: dict, params: dict) -> list[str]:
    """Notebook 08: counting close calls per estimator, the primary comparison and its family, the
    maps against exposure, anticipation with its tie-breaking control."""
    ev = metrics["events"]
    precision = lambda v: "undefined" if v["precision"]["value"] is None or v["precision"]["value"] != v["precision"][
        "value"] else f"{v['precision']['value']:.0%}"
    cmp = {k: Comparison.from_dict(v) for k, v in metrics["comparisons"].items()}
    data = metrics["data"]["test"]
    name = lambda key: ESTIMATOR_NAMES.get(key, key.replace("_", " "))
    control = Comparison.from_dict(metrics["anticipation_comparisons"]["learned_vs_ttc_then_distance_1"])
    rule = Comparison.from_dict(metrics["anticipation_comparisons"]["learned_vs_distance_module_1"])
    ratio = lambda c: f"×{math.exp(c.effect):.2f} [×{math.exp(c.low):.2f}, ×{math.exp(c.high):.2f}]"
    ends = metrics.get("thresholds_at_grid_end", [])
    first = metrics.get("anticipation_first_declared")
    return [
        f"- {data['true_events']} true close calls (TTC below {params['ttc_s']:g} s) in "
        f"{60 * data['hours']:.1f} minutes of simulated test traffic.",
        "- Counting, precision / recall / F1: " + "; ".join(
            f"{name(e)} {precision(v)} / {v['recall']['value']:.0%} / {v['f1']:.2f}" for e, v in ev.items()) + "."
        + (f" The TTC threshold of {', '.join(name(e) for e in ends)} lies at an end of the grid, so a wider grid "
           "might do better for it." if ends else ""),
        f"- The claim's primary comparison, event F1: "
        f"{in_words(cmp['module_vs_homography'], 'the distance module', 'the homography', 'F1')}.",
        f"- Secondary (Bonferroni over {len(cmp) - 1}): "
        + "; ".join(in_words(c, *(name(x) for x in k.split('_vs_')), 'F1') for k, c in cmp.items()
                    if k != "module_vs_homography") + ".",
        "- Where the close calls are, each map's correlation with the simulator's beyond the exposure map's "
        "(every detected pair's midpoint): " + _map_excess(metrics["location"], name) + ".",
        "- Warning of an onset one second ahead, average precision " + ", ".join(
            f"{v['1']['ap']:.3f} ({'the learned predictor' if p == 'learned' else name(p)})"
            for p, v in metrics["anticipation"].items()) + f" against a base rate of "
        f"{metrics['anticipation_base_rate']['1']:.4f}; the claim's comparison, against the control that breaks "
        "the module's TTC rule's ties by distance without learning: "
        + in_words(control, "the learned predictor", "TTC-then-distance", "ln AP ratio")
        + f", an AP ratio of {ratio(control)}; against the module's TTC rule alone (the comparator until 9c7ab73): "
        + in_words(rule, "the learned predictor", "the module's TTC rule", "ln AP ratio") + f", {ratio(rule)}."
        + (f" As first declared (against the TTC rule, AP points, δ = 0.05) it reads "
           f"{Comparison.from_dict(first).verdict}." if first else ""),
    ] + _warning_lines(metrics.get("warnings"), name)


def _warning_lines(warnings: dict | None, name) -> list[str]:
    """Notebook 08's false warnings per hour at the fixed recall, one line (none in older results files)."""
    if not warnings:
        return []
    recall = next(iter(warnings.values()))["recall"]
    shown = lambda w: f"{w['per_hour']:.0f} [{w['interval'][0]:.0f}, {w['interval'][1]:.0f}]"
    return [f"- False warnings per hour of test traffic at a recall of {recall:g} of the onsets, one second ahead: "
            + "; ".join(f"{_predictor(p, name)} {shown(w)}" for p, w in warnings.items()) + "."]


def _predictor(key: str, name) -> str:
    return {"learned": "the learned predictor", "ttc_then_distance": "TTC-then-distance"}.get(key, f"{name(key)}'s TTC rule")
