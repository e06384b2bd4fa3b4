"""The claims' earlier declarations (:data:`REVISIONS`): what each revised claim declared before a
revision, oldest first, with the commit that revised it, and the commits the page dates them by
(:data:`FIRST_DELTAS`, :data:`REFEREE`, :data:`GRAPH_THRESHOLD`). :mod:`thesislib.claims` defines
:class:`~thesislib.claims.Declaration`; the chapters modules pass these to their claims as
``Claim(revisions=REVISIONS[key])``."""

from __future__ import annotations

from .claims import Declaration, reads_comparison


# The claims' earlier declarations, oldest first, keyed by claim (found by git log -S / -p on the chapters
# modules; their chapter objects pass them as Claim(revisions=...)). Each holds what was then declared, as
# literals: a later change of today's δ leaves them as they were.
FIRST_DELTAS = "05e1f4e"  # 2026-12-16: the first δ and Δ (DECLARED_WHEN)
_SIGN_ALONE = "declared after this interval had been computed; until then the verdict was the interval's sign alone"
_CM, _CM_REASON = 0.05, ("5 cm: a tenth of the 0.5 m steps in which gaps between vehicles are judged; a smaller gain "
                         "would change no close-call decision")
_TABLE_4_2 = 0.2435  # Δ: Table 4.2's no-pixel mean minus its D_d mean
_CONTROL = ("D_d − its control arm (D_d's second stage without pixels), test frames (weighted by their pairs, runs "
            "paired)", "the control arm")
_GN = ("GN − baseline, data-set F1 with predicted boxes on the test scenes (runs and scenes paired)",
       "the VMRN-like baseline")
_GN_VALIDATION = Declaration(measured="GN − baseline, each run's validation F1 with predicted boxes (runs paired)",
                             comparator=_GN[1], since="387860c", revised_in="242fa5d", reason="the thresholds are "
                             "chosen on the validation scenes: moved to the test scenes, by per-scene counts")
_UNSEEN = ("spherical − planar view, distance error on unseen poses (today's arms)", "planar crops")
_UNMATCHED = ("GN − baseline, open-loop success, each model's graph at its own F1 threshold", "the baseline's graph")
_HOMOGRAPHY = ("distance module − homography, event F1 on the test sequences, the homography's distance between "
               "the boxes' bottom-centre ground points", "the homography of the boxes' bottom centres")
_LN_125 = 0.2231  # ln 1.25, rounded as the claim declares it
_PICK_REASON = "one episode in twenty picked or failed: the smallest change in success a bin-picking cell would " \
    "notice over a shift"
_F1_REASON = ("3 F1 points: about one edge decision in thirty, the smallest gain that would change the picking order of "
              "a typical cluttered scene of 10-20 edges")


def _no_delta(what: tuple[str, str], since: str, primary=None, reason: str = "δ " + _SIGN_ALONE) -> Declaration:
    """A primary whose intervals came before any δ: no δ declared, revised at :data:`FIRST_DELTAS`."""
    return Declaration(measured=what[0], comparator=what[1], since=since, revised_in=FIRST_DELTAS, reason=reason,
                       primary=primary)


REFEREE = "3e1f0ec"  # issue 45's first part: Table 4.2's contrast, the by-construction rule (DECLARED_WHEN)
_CONTROL_READ = reads_comparison("comparisons", "pixels_vs_control")
# notebook 06's D_d − control before any δ, the first declaration of both of its claims
_CONTROL_NO_DELTA = _no_delta(_CONTROL, "242fa5d", _CONTROL_READ, "δ = 5 cm and Δ " + _SIGN_ALONE)


def _control_with_table_4_2(reason: str) -> Declaration:
    """D_d − control as declared at :data:`FIRST_DELTAS` (δ = 5 cm, Table 4.2's Δ), revised at
    :data:`REFEREE` for ``reason``."""
    return Declaration(measured=_CONTROL[0], comparator=_CONTROL[1], since=FIRST_DELTAS, revised_in=REFEREE,
                       reason=reason, primary=_CONTROL_READ, smallest_effect=_CM, smallest_effect_reason=_CM_REASON,
                       thesis_effect=_TABLE_4_2)


GRAPH_THRESHOLD = "fb20d8c"  # issue 46: the detector's score threshold chosen for the graph


def _at_box_f1(what: tuple[str, str], since: str = FIRST_DELTAS, by_construction: bool = False) -> Declaration:
    """A primary with the detector's boxes as declared with δ = 0.03 F1, when those boxes were kept from
    the detector's held-out box-F1 threshold, revised at :data:`GRAPH_THRESHOLD`."""
    return Declaration(measured=what[0] + ", boxes kept from the detector's box-F1 threshold", comparator=what[1],
                       since=since, revised_in=GRAPH_THRESHOLD, reason="revised after book runs had computed it: the "
                       "boxes now kept from the score threshold at which the ground-truth-trained models reach the "
                       "best end-to-end F1 on validation (graph_threshold = box_f1 gives the earlier boxes)",
                       smallest_effect=0.03, smallest_effect_reason=_F1_REASON,
                       direction_by_construction=by_construction)


REVISIONS: dict[str, tuple[Declaration, ...]] = {
    "pixels_help_distance": (
        Declaration(measured="D_d − D_d^no-pixel, each run's best validation error (runs unpaired)",
                    comparator="the no-pixel runs", since="387860c", revised_in="242fa5d", reason="the validation "
                    "errors chose each run's best epoch: moved to test frames, against a control arm given D_d's "
                    "further training without pixels"),
        _CONTROL_NO_DELTA,
        _control_with_table_4_2("Δ is Table 4.2's no-pixel mean minus its D_d mean, a contrast with D_d^no-pixel: "
                                "the primary became D_d − no-pixel, and D_d − control a claim of its own with δ only")),
    "pixels_beyond_training": (
        _CONTROL_NO_DELTA,
        _control_with_table_4_2("Δ (Table 4.2's no-pixel mean minus its D_d mean) includes the further training "
                                "this contrast holds equal, so it is no size of it: δ only; Δ judges D_d − no-pixel")),
    "pixels_help_under_noise": (
        _no_delta(("D_d − control at each box-noise level, test frames, each at 95 %, agreeing where every level "
                   "agrees", _CONTROL[1]), "242fa5d", reason="one primary, the error averaged over the levels, with "
                  "δ = 5 cm " + _SIGN_ALONE + "; the levels became its Bonferroni family"),),
    "views_under_unseen_cameras": (
        _no_delta(_UNSEEN, "44f283a", reads_comparison("comparisons", "spherical_vs_planar_unseen")),
        Declaration(measured=_UNSEEN[0], comparator=_UNSEEN[1], since=FIRST_DELTAS, revised_in="e4028f4",
                    reason="revised after a book run had computed it: asked as an interaction, planar's generalisation "
                    "gap minus the spherical view's on extrapolated poses, with a rays-only control",
                    primary=reads_comparison("comparisons", "spherical_vs_planar_unseen"), smallest_effect=_CM,
                    smallest_effect_reason=_CM_REASON),
        Declaration(measured="planar's generalisation gap − the spherical view's, extrapolated poses, without a gate",
                    comparator="planar crops", since="e4028f4", revised_in="9b10e6b",
                    reason="revised after book runs in which no pixel arm had beaten the rays-only control: the gap is "
                    "now tested only where both views beat rays only on seen poses (a view with nothing to lose has "
                    "a small gap), and steeper (pitch only) and taller (height only) poses split the extrapolation",
                    primary=reads_comparison("comparisons", "gap_spherical_vs_planar_extrapolated"),
                    smallest_effect=_CM, smallest_effect_reason=_CM_REASON)),
    "module_counts_close_calls": (
        _no_delta(_HOMOGRAPHY, "f97d6a0", None, "the claim and its δ declared after the notebook had shown this "
                  "comparison (2026-12-15), judged until then by the interval's sign alone"),
        Declaration(measured=_HOMOGRAPHY[0], comparator=_HOMOGRAPHY[1], since=FIRST_DELTAS, revised_in="9c7ab73",
                    reason="revised after book runs: the homography measured the distance between the boxes' "
                    "bottom-centre ground points, a point on each vehicle's near side, while the truth and the module "
                    "measure the closest gap; it now estimates that gap (the same distance less an offset fitted on "
                    "the validation boxes), and the claim no longer says the module sees pixels", smallest_effect=0.05,
                    smallest_effect_reason="5 F1 points: one close call in twenty found or missed, the smallest change "
                    "a traffic-safety count would report")),
    "learned_anticipates_onsets": (
        Declaration(measured="learned − the module's TTC rule, AP difference at 1 s (AP points)",
                    comparator="the distance module's TTC rule", since="83c0903", revised_in="1a270e9",
                    reason="revised after the first book run had read it as negligible: onsets are rare, so a fixed "
                    "number of AP points calls a several-fold gain negligible; the ln AP ratio, δ = ln 1.25",
                    primary=reads_comparison("anticipation_first_declared"), smallest_effect=0.05,
                    smallest_effect_reason="5 AP points: one warning in twenty right or wrong at the same recall, the "
                    "smallest change an operator of a warning system would notice"),
        Declaration(measured="learned / the module's TTC rule, ln AP ratio at 1 s",
                    comparator="the distance module's TTC rule", since="1a270e9", revised_in="9c7ab73",
                    reason="revised after book runs: the comparator became the control that breaks the TTC rule's "
                    "ties by distance (AUC 0.57 for the rule alone, whose candidates tie), so that a win is more than "
                    "tie-breaking, and the predictor is fitted on the validation sequences instead of the module's "
                    "in-sample estimates of its training sequences (read here with today's fit)",
                    primary=reads_comparison("anticipation_comparisons", "learned_vs_distance_module_1"),
                    smallest_effect=_LN_125, smallest_effect_reason="ln 1.25: a quarter more average precision")),
    "spherical_beats_planar": (
        _no_delta(("spherical − planar RPN, mean test error of the best c of each (chosen on validation) at the "
                   "budget", "the planar RPN"), "242fa5d", reads_comparison("comparisons", "best_at_budget")),),
    **{f"gn_beats_baseline_{family}": (_GN_VALIDATION, _no_delta(_GN, "242fa5d", reads_comparison(
        "comparisons", family, "f1_pred_boxes")), _at_box_f1(_GN)) for family in ("bin", "table", "vmrd")},
    "gap_not_only_detector": (
        Declaration(measured="perfect module − GN trained on ground truth, F1 with the detector's boxes, `bin`",
                    comparator="a perfect relationship module on the same boxes", since=FIRST_DELTAS,
                    revised_in=REFEREE, reason="no module beats a perfect one, so an interval above 0 is no "
                    "evidence: judged on its size alone, agreeing only when the interval's low end exceeds δ",
                    primary=reads_comparison("comparisons", "bin", "ceiling_vs_gn_pred_boxes"), smallest_effect=0.03,
                    smallest_effect_reason=_F1_REASON),
        _at_box_f1(("perfect module − GN trained on ground truth, F1 with the detector's boxes, `bin`, on its size",
                    "a perfect relationship module on the same boxes"), since=REFEREE, by_construction=True)),
    "detections_close_gap": (
        Declaration(measured="GN trained on detections − on ground truth, F1 difference with the detector's boxes, "
                    "`bin` (runs and scenes paired)", comparator="the GN trained on ground truth", since=FIRST_DELTAS,
                    revised_in="435f823", reason="revised after book runs had computed it: one δ in F1 points is a "
                    "different share of the score under different detectors, so the ln F1 ratio (δ = ln 1.25), with "
                    "fold detectors at the headline's iterations and the score threshold chosen for the graph",
                    primary=reads_comparison("detections_first_declared"), smallest_effect=0.03,
                    smallest_effect_reason=_F1_REASON),),
    "better_graph_picks_better": (
        _no_delta(_UNMATCHED, "726ea1b", reads_comparison("comparisons", "gn_vs_baseline_success"), "the claim and its δ "
                  "declared after the notebook had shown this comparison (2026-12-15), judged until then by its sign"),
        Declaration(measured=_UNMATCHED[0], comparator=_UNMATCHED[1], since=FIRST_DELTAS, revised_in="c441913",
                    reason="revised after book runs had computed it: the baseline's edge threshold matched on "
                    "validation scenes to remove as many objects as the GN, so that a better graph is compared",
                    primary=reads_comparison("comparisons", "gn_vs_baseline_success"), smallest_effect=0.05,
                    smallest_effect_reason=_PICK_REASON),
        Declaration(measured="GN − baseline, open-loop success, the baseline's edge threshold matched on validation "
                    "scenes to the GN's mean removals, every episode", comparator="the baseline at the matched "
                    "threshold", since="c441913", revised_in="9c7ab73", reason="revised after book runs: the match "
                    "was degenerate on the bin family (both models plan 0-0.17 removals at any threshold there, so the "
                    "matched threshold was the baseline's own) and left the test removals unequal; each model now "
                    "removes its k likeliest ancestors of the target, k the oracle's removals in that episode, read on "
                    "the episodes whose target the detector found (book and full no longer play the matched "
                    "baseline)", smallest_effect=0.05, smallest_effect_reason=_PICK_REASON)),
}
