"""The thesis's quantitative claims, each set beside what our notebooks measured.

The book's "Thesis vs reproduction" page is generated from this table and the results files:
one row per claim, with the thesis's figure, ours at the ``book`` profile (or whichever profile
the book was built at), ours at ``full`` when a full run was committed, and a verdict computed
from our numbers. A claim whose notebook has not been written (or run) yet says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .results import changed_code
from .stats import VERDICTS, Comparison

Metrics = Mapping[str, Any]


@dataclass(frozen=True)
class Claim:
    key: str
    where: str  # section, figure or table of the thesis
    statement: str  # the claim, in our words
    thesis: str  # the thesis's figure
    notebook: str  # the notebook that measures it
    ours: Callable[[Metrics], str] | None = None  # our figure, from that notebook's metrics
    verdict: Callable[[Metrics], str] | None = None  # agrees / differs, from that notebook's metrics
    optional: bool = False  # a row only when a results file exists (a run on data we cannot ship)
    kind: str = "reproduction"  # reproduction: the thesis's claim tested; design: what our data or setup contains


KINDS = ("reproduction", "design")
STALE = "the results file lacks this claim's numbers (made by older code: rerun its notebook)"


def _counts_ours(m: Metrics) -> str:
    lc = m["labelling_counts"]
    n = lc["n"].index(5)
    return (f"n = 5: 10^{lc['log10_c4'][n]:.2f} c4 vs 10^{lc['log10_c3'][n]:.2f} c3 labellings; "
            f"enumeration for n ≤ 4 {'agrees' if lc['enumeration_agrees'] else 'DISAGREES'}")


def _counts_verdict(m: Metrics) -> str:
    lc = m["labelling_counts"]
    fewer = all(c3 < c4 for c3, c4 in zip(lc["log10_c3"], lc["log10_c4"]))
    return "agrees" if lc["enumeration_agrees"] and fewer else "differs"


def _detector_gap_ours(m: Metrics) -> str:
    s = m["sweep_miss"]
    f = m["sweep_hallucination"]
    return (f"perfect classifier: F1 {s['thesis']['f1'][0]:.2f} → {s['thesis']['f1'][-1]:.2f} as the miss rate goes "
            f"0 → {s['rates'][-1]:.2f}; → {f['thesis']['f1'][-1]:.2f} at hallucination rate {f['rates'][-1]:.2f}")


def _detector_gap_verdict(m: Metrics) -> str:
    s, f = m["sweep_miss"]["thesis"]["f1"], m["sweep_hallucination"]["thesis"]["f1"]
    return ("holds (detector errors alone lower F1: a property of the metric)" if s[-1] < s[0] and f[-1] < f[0]
            else "does not hold")


def _box_gap_ours(m: Metrics) -> str:
    f = m["f1"]
    return "; ".join(f"`{family}`: GN {sum(f[family]['gn']['test_gt_boxes']) / len(f[family]['gn']['test_gt_boxes']):.3f} "
                     f"with GT boxes vs {sum(f[family]['gn']['test_pred_boxes']) / len(f[family]['gn']['test_pred_boxes']):.3f} "
                     f"with predicted boxes" for family in f)


def _box_gap_verdict(m: Metrics) -> str:
    return "; ".join(f"`{family}`: " + _stated(Comparison.from_dict(c["gn_gt_vs_pred_boxes"]), "F1")
                     for family, c in m["comparisons"].items())


def _two_cycles_ours(m: Metrics) -> str:
    st = m["statistics"]
    return "; ".join(f"{family}: {100 * st[family]['scenes_with_two_cycle']:.0f} % of {st[family]['scenes']} scenes "
                     f"have a 2-cycle, {100 * st[family]['edges_in_two_cycle']:.0f} % of edges lie in one" for family in st)


def _two_cycles_verdict(m: Metrics) -> str:
    found = any(v["scenes_with_two_cycle"] > 0 for v in m["statistics"].values())
    return ("holds (2-cycles occur and our labels keep them: our interlocking shapes make them)" if found
            else "does not hold (no 2-cycle found)")


def _props_ours(m: Metrics) -> str:
    parts = [f"{k[5:].replace('_', '.')}: {'holds' if m[k]['holds'] else 'FAILS'} ({m[k]['cases']} cases, "
             f"worst {m[k]['largest_violation']:.0e})" for k in ("prop_4_1", "prop_4_2", "prop_4_3")]
    return "; ".join(parts)


def _props_verdict(m: Metrics) -> str:
    ok = all(m[k]["holds"] for k in ("prop_4_1", "prop_4_2", "prop_4_3"))
    remark = m["prop_4_1"].get("proof_remarks", {})
    if ok and remark.get("half_turn_same_projections") is False:
        return "agrees (two proof steps corrected)"
    return "agrees" if ok else "differs"


def _params_ours(m: Metrics) -> str:
    pc = m["param_counts"]
    return "; ".join(f"c = {c}: {pc['spherical'][c]:,} spherical vs {pc['planar'][c]:,} planar" for c in ("1", "13"))


def _params_verdict(m: Metrics) -> str:
    pc = m["param_counts"]
    larger = all(pc["spherical"][c] > pc["planar"][c] for c in pc["spherical"])
    return ("partly (spherical larger at every c, as in the thesis; our networks are much smaller)" if larger
            else "differs")


def _spherical_ours(m: Metrics) -> str:
    best, cmp = m["best_p20_at_10s"], m["comparisons"]
    fmt = lambda v: "—" if v is None else f"{v:.1f} %"
    wins = m["spherical_lower_at_budget"]
    return (f"test, c chosen on validation (spherical {cmp['best_c']['spherical']}, planar {cmp['best_c']['planar']}): "
            f"p20 after 10 s ({'2 CPU cores' if m.get('device', 'cpu') == 'cpu' else m['device']}) "
            f"{fmt(best['spherical'])} vs {fmt(best['planar'])}; mean error after "
            f"{cmp['epochs']} epochs: {_stated(Comparison.from_dict(cmp['best_at_epochs']), 'points')}; spherical lower with an "
            f"interval above 0 for {wins['wins']} of {wins['of']} values of c at the budget")


def _spherical_verdict(m: Metrics) -> str:
    cmp = m["comparisons"]
    return f"at {cmp['budget_s']:g} s: " + _stated(Comparison.from_dict(cmp["best_at_budget"]), "points")


def _pixels_ours(m: Metrics) -> str:
    t = m["test_mae_m"]
    span = lambda v: f"{min(v):.3f}–{max(v):.3f}" if len(v) > 1 else f"{v[0]:.3f}"
    return (f"test: D_d {span(t['pixels'])} m, control arm {span(t['control'])} m, no-pixel {span(t['no_pixel'])} m "
            f"({len(t['pixels'])}, {len(t['control'])} and {len(t['no_pixel'])} runs); D_d vs no-pixel, the thesis's "
            f"comparison: {_stated(Comparison.from_dict(m['comparisons']['pixels_vs_no_pixel']), 'm')}")


def _pixels_verdict(m: Metrics) -> str:
    return "against the control arm: " + _stated(Comparison.from_dict(m["comparisons"]["pixels_vs_control"]), "m")


def _noise_ours(m: Metrics) -> str:
    s = m["noise_sweep"]
    first, last = min(s["pixels"]), max(s["pixels"])
    return (f"test, D_d vs control: k = {first}: {s['pixels'][first]:.2f} vs {s['control'][first]:.2f} m, "
            f"k = {last}: {s['pixels'][last]:.2f} vs {s['control'][last]:.2f} m")


def _noise_verdict(m: Metrics) -> str:
    by_level = {k: Comparison.from_dict(c) for k, c in m["comparisons"]["pixels_vs_control_by_noise"].items()}
    counts = {v: [k for k, c in by_level.items() if c.verdict == v] for v in VERDICTS}
    if len(counts["agrees"]) == len(by_level):
        return f"agrees (interval above 0 at all {len(by_level)} levels)"
    if counts["differs"]:
        return (f"differs (higher with pixels at k = {', '.join(counts['differs'])}; lower at {len(counts['agrees'])} "
                f"of {len(by_level)} levels)")
    return (f"inconclusive at k = {', '.join(counts['inconclusive'])}; agrees at {len(counts['agrees'])} of "
            f"{len(by_level)} levels")


def _stated(c, unit: str) -> str:
    """A verdict of :mod:`thesislib.stats` with its effect and interval, for the table."""
    runs = c.n if isinstance(c.n, int) else f"{c.n[0]} vs {c.n[1]}"
    return (f"{c.verdict} (effect {c.effect:+.3f} {unit}, 95 % interval [{c.low:+.3f}, {c.high:+.3f}], "
            f"{runs} run{'' if runs == 1 else 's'})")


def _gn_ours(family: str) -> Callable[[Metrics], str]:
    def ours(m: Metrics) -> str:
        f, c = m["f1"][family], m["comparisons"][family]
        span = lambda v: "—" if None in v else f"{min(v):.3f}" if len(v) == 1 else f"{min(v):.3f}–{max(v):.3f}"
        return (f"`{family}`, test F1 with predicted boxes: GN {span(f['gn']['test_pred_boxes'])} vs baseline "
                f"{span(f['baseline']['test_pred_boxes'])}; with GT boxes {span(f['gn']['test_gt_boxes'])} vs "
                f"{span(f['baseline']['test_gt_boxes'])}, {_stated(Comparison.from_dict(c['f1_gt_boxes']), 'F1')}; "
                f"AP (GT boxes) {span(f['gn']['test_ap_gt_boxes'])} vs {span(f['baseline']['test_ap_gt_boxes'])}")
    return ours


def _gn_verdict(family: str) -> Callable[[Metrics], str]:
    def verdict(m: Metrics) -> str:
        # run k of both models shares seed k and the test scenes: paired by run and by scene
        return "predicted boxes: " + _stated(Comparison.from_dict(m["comparisons"][family]["f1_pred_boxes"]), "F1")
    return verdict


CLAIMS: tuple[Claim, ...] = (
    Claim("c3_loses_information", "§3.3", "Ternary pair labels (VMRN's c3) cannot encode every scene; "
          "four-class pair labels (c4) are equivalent to directed binary labels (c2).",
          "|C3| = 3^(n(n-1)/2) < |C4| = 4^(n(n-1)/2)", "01_graph_metrics", _counts_ours, _counts_verdict),
    Claim("detector_errors_lower_f1", "§3.5, Figs 3.9–3.10", "The thesis's F1 counts the detector's misses and "
          "inventions, so detector errors alone lower it (a perfect relationship classifier on a simulated "
          "detector).", "part of the gap is the detector's", "01_graph_metrics", _detector_gap_ours,
          _detector_gap_verdict, kind="design"),
    Claim("pred_boxes_lower_f1", "§3.6, Figs 3.9–3.10", "F1 with predicted boxes lies far below F1 with "
          "ground-truth boxes (ours: the graph network on the test scenes, both kinds of boxes).",
          "large gap between GT-box and predicted-box F1", "03_relationship_models", _box_gap_ours, _box_gap_verdict),
    Claim("two_cycles_missing", "§3.2, §3.6", "Real clutter has 2-cycles, which MetaGraspNetV2's and VMRD's "
          "labels lack.", "2-cycles absent from the labels", "02_bin_scenes", _two_cycles_ours, _two_cycles_verdict,
          kind="design"),
    Claim("gn_beats_baseline_bin", "§3.6, Fig 3.9", "The graph network beats the VMRN-like baseline in "
          "F1 with predicted boxes on synthetic bins (ours: on test scenes, thresholds chosen on validation).", "GN above baseline over 10^5 iterations",
          "03_relationship_models", _gn_ours("bin"), _gn_verdict("bin")),
    Claim("gn_beats_baseline_table", "§3.6, Fig 3.10", "On the second data set (VMRD) the graph network is "
          "at least modestly better (our stand-in: the table family).", "modest improvement",
          "03_relationship_models", _gn_ours("table"), _gn_verdict("table")),
    Claim("gn_beats_baseline_vmrd", "§3.6, Fig 3.10 (VMRD)", "On VMRD itself (a researcher's run of notebook 03 with "
          "data_source = vmrd) the graph network is at least modestly better.", "modest improvement",
          "03_relationship_models-vmrd", _gn_ours("vmrd"), _gn_verdict("vmrd"), optional=True),
    Claim("props_4_1_to_4_3", "§4.3, Props 4.1–4.3", "Rectilinear projection preserves projected distances "
          "only under rotations about the optical axis (and π-rotations about orthogonal axes); spherical "
          "projection under all rotations.", "proved", "04_projection_invariance", _props_ours, _props_verdict),
    Claim("rpn_param_counts", "§4.4, Table 4.1", "Parameter counts of the planar and spherical RPNs for each "
          "channel setting c.", "Table 4.1", "05_spherical_disks", _params_ours, _params_verdict),
    Claim("spherical_beats_planar", "§4.4, Fig 4.8", "The spherical RPN reaches a lower error on the cap's curved "
          "diameter for the same training time (ours: the mean test error of the best c of each, chosen on validation).", "≈ 7 % vs > 10 % after 10 s",
          "05_spherical_disks", _spherical_ours, _spherical_verdict),
    Claim("pixels_help_distance", "§4.5, Table 4.2", "Pixels lower the distance error: D_d against the boxes only "
          "(ours: on test frames, against a control arm given the same second stage without pixels).",
          "0.873–0.960 m vs 1.146–1.191 m", "06_vehicle_distances", _pixels_ours, _pixels_verdict),
    Claim("pixels_help_under_noise", "§4.5, Fig 4.12", "With pixels the error stays lower across box-noise "
          "levels k_noise in [0, 0.4] (ours: against the control arm, each level's interval).", "lower at every k_noise", "06_vehicle_distances", _noise_ours, _noise_verdict),
)


def older_code(record: Mapping[str, Any], root=None) -> str | None:
    """``None`` when ``record`` was made by today's thesislib code; else a note naming the modules
    changed since (or saying that it cannot tell)."""
    changed = changed_code(record, root)
    if changed is None:
        return "made by code of unknown revision"
    if not changed:
        return None
    names = ", ".join(p.removeprefix("thesislib/") for p in changed[:6]) + (", …" if len(changed) > 6 else "")
    return f"made by older code: {names} changed since"


def comparison_rows(results: Mapping[str, Mapping[str, Any]], full: Mapping[str, Mapping[str, Any]],
                    kind: str | None = None) -> list[dict[str, str]]:
    """One row per claim (of ``kind``, or all): where, statement, thesis, ours (this build's
    profile), ours (full), verdict. An optional claim has a row only when one of the two holds its
    notebook's results file."""
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    rows, older_of = [], {}
    for claim in CLAIMS:
        if kind is not None and claim.kind != kind:
            continue
        if claim.optional and claim.notebook not in results and claim.notebook not in full:
            continue
        def read(reader, records):
            rec = records.get(claim.notebook)
            if rec is None or reader is None:
                return None
            try:
                return reader(rec["metrics"])
            except (KeyError, TypeError, IndexError):  # a file written before this claim's numbers existed
                return STALE

        ours, ours_full = read(claim.ours, results), read(claim.ours, full)
        if ours_full not in (None, STALE) and claim.notebook not in older_of:  # once per notebook
            older_of[claim.notebook] = older_code(full[claim.notebook])
        older = older_of.get(claim.notebook) if ours_full not in (None, STALE) else None
        if older:
            ours_full += f" ({older})"
        if claim.ours is None:
            verdict = "not reproduced yet"
        elif ours is None and ours_full is None:
            verdict = f"no results file for {claim.notebook}"
        else:
            verdict = read(claim.verdict, full if claim.notebook in full else results) or "—"
            if older and claim.notebook in full:
                verdict = f"provisional: {verdict}"
        rows.append({"where": claim.where, "claim": claim.statement, "thesis": claim.thesis,
                     "ours": ours or "—", "ours_full": ours_full or "—", "verdict": verdict})
    return rows
