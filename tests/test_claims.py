"""The thesis-vs-reproduction table is built from results files, and says what is missing."""

import json
from pathlib import Path

import numpy as np
import pytest

from thesislib.binpicking.chapters import ArmScores, PredictorScores, RunScores
from thesislib.claims import STALE, all_claims, comparison_rows
from thesislib.results import jsonable
from thesislib.stats import Comparison, compare, compare_f1, f1_from_counts, verdict


REVISED_49 = "9c7ab73"  # the commit that revised notebooks 08's and 09's claims (issue 49)
REVISED_GATE = "9b10e6b"  # the commit that gated notebook 07's gaps on beating rays only (issue 49)

def _record(metrics):
    """A results record as the page reads it: through the results file's JSON round trip, which
    writes an unbounded interval's infinities as null."""
    return {"metrics": json.loads(json.dumps(jsonable(metrics))), "provenance": {"code": {}}}  # today's code


def test_rows_for_every_claim_even_without_results():
    rows = comparison_rows({}, {})
    shown = [c for c in all_claims() if not c.optional]
    assert len(rows) == len(shown) < len(all_claims())  # the VMRD row waits for a VMRD results file
    for claim, row in zip(shown, rows):
        expected = "not reproduced yet" if claim.ours is None else f"no results file for {claim.notebook}"
        assert row["verdict"] == expected and row["ours"] == "—"


def test_measured_claims_read_the_metrics_and_prefer_the_full_run():
    lc = {"n": [2, 3, 4, 5], "log10_c4": [0.6, 1.8, 3.6, 6.0], "log10_c3": [0.5, 1.4, 2.9, 4.8],
          "enumeration_agrees": True}
    sweep = lambda f1: {"rates": [0.0, 0.5], "thesis": {"precision": f1, "recall": f1, "f1": f1},
                        "fp_types": {"1": [0, 1]}, "fn_types": {"1": [0, 1]},
                        "vmrn": {"recall": f1, "precision": f1, "image_accuracy": f1}}
    book = {"01_graph_metrics": _record({"labelling_counts": lc, "sweep_miss": sweep([1.0, 0.4]),
                                         "sweep_hallucination": sweep([1.0, 0.5])})}
    full = {"01_graph_metrics": _record({"labelling_counts": {**lc, "enumeration_agrees": False},
                                         "sweep_miss": sweep([1.0, 1.0]), "sweep_hallucination": sweep([1.0, 1.0])})}
    rows = {r["where"]: r for r in comparison_rows(book, {})}
    assert rows["§3.3"]["verdict"].startswith("holds") and "10^6.00" in rows["§3.3"]["ours"]
    assert rows["§3.5, Figs 3.9–3.10"]["verdict"].startswith("holds")
    rows = {r["where"]: r for r in comparison_rows(book, full)}
    assert rows["§3.3"]["verdict"].startswith("does not hold")  # the full run decides when there is one
    assert "DISAGREES" in rows["§3.3"]["ours_full"]
    assert rows["§3.5, Figs 3.9–3.10"]["verdict"] == "does not hold"
    kinds = {k: {r["where"] for r in comparison_rows(book, full, kind=k)} for k in ("reproduction", "design")}
    assert {"§3.5, Figs 3.9–3.10", "§3.3", "§3.6, Figs 3.9–3.10"} <= kinds["design"]  # hold by construction
    assert "§3.6, Fig 3.9" in kinds["reproduction"] and not kinds["design"] & kinds["reproduction"]


def _distance_record(gain, runs=3, levels=("0.00", "0.20", "0.40"), seed=0):
    """Notebook 06's metrics as it makes them, from per-frame test errors: D_d is ``gain`` below its
    control arm, and the no-pixel runs 5 cm above the control (what more training adds)."""
    rng = np.random.default_rng(seed)
    pairs = rng.integers(1, 8, size=30)
    control = 1.0 + rng.normal(0, 0.05, (runs, 1)) + rng.normal(0, 0.2, (runs, 30))
    pixels = control - gain + rng.normal(0, 0.02, (runs, 30))
    c = lambda a, b: compare(a, b, lower_is_better=True, weights=pairs).as_dict()
    by_level = {k: c(pixels - g, control) for k, g in zip(levels, (0.0, 0.1 * np.sign(gain), 0.0))}
    over = c(pixels - 0.1 * np.sign(gain) / 3, control)
    return {"06_vehicle_distances": _record({
        "test_mae_m": {"pixels": pixels.mean(1).tolist(), "control": control.mean(1).tolist(),
                       "no_pixel": (control.mean(1) + 0.05).tolist()},
        "comparisons": {"pixels_vs_control": c(pixels, control), "pixels_vs_no_pixel": c(pixels, control + 0.05),
                        "control_vs_no_pixel": c(control, control + 0.05),
                        "pixels_vs_control_over_noise": over, "pixels_vs_control_by_noise": by_level},
        "noise_sweep": {arm: dict(zip(levels, (1.0, 1.1, 1.5))) for arm in ("pixels", "control", "no_pixel")}})}


def _distance_rows(rec):
    rows = {r["where"]: r for r in comparison_rows(rec, {})}
    return rows["§4.5, Table 4.2"], rows["§4.5, Table 4.2: training held equal"], rows["§4.5, Fig 4.12"]


def test_distance_claims_follow_the_numbers():
    """Section 4.5's verdicts are thesislib.stats comparisons made from per-frame test errors as
    notebook 06 makes them: Table 4.2's claim D_d against D_d^no-pixel, the pixels' own share D_d
    against its control arm, and the noise sweep against the control."""
    table, control, sweep = _distance_rows(_distance_record(0.3))
    assert table["verdict"].startswith("D_d − no-pixel, the thesis's contrast: agrees (effect +0.3")
    assert "3 runs" in table["verdict"] and "control arm" in table["ours"] and "3, 3 and 3 runs" in table["ours"]
    assert control["verdict"].startswith("D_d − its control arm: agrees (effect +0.3") and control["kind"] == "beyond"
    assert sweep["verdict"].startswith("averaged over the noise levels: agrees") and "k = 0.40: 1.50 vs 1.50 m" in sweep["ours"]
    assert set(sweep["secondary"]) == {"k = 0.00", "k = 0.20", "k = 0.40"} and sweep["smallest_effect"] == 0.05
    assert set(table["secondary"]) == {"control − no-pixel (what more training adds)"} and not control["secondary"]
    table, control, sweep = _distance_rows(_distance_record(-0.3))
    assert ": differs" in table["verdict"] and ": differs" in control["verdict"] and ": differs" in sweep["verdict"]
    _, control, _ = _distance_rows(_distance_record(0.0))
    assert control["verdict"].startswith("D_d − its control arm: negligible") or "inconclusive" in control["verdict"]
    table, control, _ = _distance_rows(_distance_record(0.3, runs=1))
    assert "exploratory" in table["verdict"] and "exploratory" in control["verdict"]  # one run carries no verdict


def test_the_thesis_effect_judges_only_the_thesiss_own_contrast():
    """Δ = Table 4.2's no-pixel mean minus its D_d mean judges D_d against D_d^no-pixel (the stored
    comparison whose arms are pixels and no_pixel), not D_d against the control arm, whose contrast
    holds the further training equal: that is a claim of its own with δ only. (Before, Δ was applied
    to the control contrast, which read a real gain of 0.1 m as "smaller".)"""
    from thesislib.traffic.distance.report import ARM_PAIRS

    assert ARM_PAIRS["pixels_vs_no_pixel"][:2] == ("pixels", "no_pixel")
    table, control, _ = _distance_rows(_distance_record(0.1))
    assert table["thesis_effect"] == 0.2435 and table["primary"].thesis_effect == 0.2435
    assert table["primary"].effect == pytest.approx(0.15, abs=0.01)  # D_d − no-pixel: the gain and the training's
    assert table["primary"].verdict == "smaller", table["verdict"]  # 0.15 m, the thesis's 0.24 m excluded from above
    assert control["thesis_effect"] is None and control["primary"].thesis_effect is None
    assert control["primary"].verdict == "agrees", control["verdict"]  # 0.1 m: at least the pixels' share is real
    # the claim's earlier declaration (Δ on the control contrast) is read on the same data beside it
    before = control["earlier"][-1]
    assert before["declaration"].thesis_effect == 0.2435 and before["decisive"].verdict == "smaller"
    assert "as declared until 3e1f0ec" in control["verdict"] and ": smaller (effect +0.1" in control["verdict"]
    # every claim that carries a Δ: only Table 4.2's, on its own contrast
    with_delta = {c.key: c for c in all_claims() if c.thesis_effect is not None}
    assert set(with_delta) == {"pixels_help_distance"}
    assert with_delta["pixels_help_distance"].primary(_view("06_vehicle_distances", _distance_record(0.1))) == \
        Comparison.from_dict(_distance_record(0.1)["06_vehicle_distances"]["metrics"]["comparisons"]["pixels_vs_no_pixel"])


def _view(notebook, records):
    from thesislib.profiles import chapter

    return chapter(notebook).view(records[notebook]["metrics"])


def test_spherical_claims_follow_the_numbers():
    """Section 4.4's verdict is the thesislib.stats comparison at the budget, made from per-cap test
    errors as notebook 05 makes them."""
    rng = np.random.default_rng(1)

    def record(gain, runs=3):
        planar = 20 + rng.normal(0, 1, (runs, 1)) + rng.gamma(2, 5, (runs, 200))
        spherical = planar - gain + rng.normal(0, 0.5, (runs, 200))
        c = compare(spherical, planar, lower_is_better=True).as_dict()
        counts = {"spherical": {"1": 100, "13": 8000}, "planar": {"1": 90, "13": 4000}}
        return {"05_spherical_disks": _record({
            "param_counts": counts, "best_p20_at_10s": {"spherical": 7.0, "planar": None},
            "spherical_lower_at_budget": {"wins": 1, "losses": 0, "of": 3},
            "comparisons": {"best_c": {"spherical": "13", "planar": "3"}, "budget_s": 10.0, "epochs": 3,
                            "best_at_budget": c, "best_at_epochs": c}})}

    def row(rec):
        return {r["where"]: r for r in comparison_rows(rec, {})}["§4.4, Fig 4.8"]

    assert row(record(5.0))["verdict"].startswith("best of each, at the budget: agrees (effect +")
    assert row(record(-5.0))["verdict"].startswith("best of each, at the budget: differs")
    assert "inconclusive" in row(record(0.0))["verdict"] or "negligible" in row(record(0.0))["verdict"]
    assert "exploratory" in row(record(5.0, runs=1))["verdict"]
    ours = row(record(5.0))["ours"]
    assert "spherical 13, planar 3" in ours and "7.0 % vs —" in ours and "after 3 epochs: agrees" in ours
    rows = {r["where"]: r for r in comparison_rows(record(5.0), {})}
    # a design check that can fail: our ratio (1.1 and 2.0) is not within 25 % of the thesis's (3.3 and 3.8)
    table = rows["§4.4, Table 4.1"]
    assert table["verdict"].startswith("does not hold") and "8,000 spherical" in table["ours"] and table["kind"] == "design"
    from thesislib.spherical.chapters import TABLE_4_1, params_check
    assert all(v["within"] for v in params_check({k: {c: n for c, n in zip(TABLE_4_1, col)} for k, col in
                                                  zip(("spherical", "planar"), zip(*TABLE_4_1.values()))}).values())


def _relationship_metrics(gain, runs=3, family="bin", seed=0):
    """Notebook 03's metrics for one family, made as it makes them: per-scene counts of both models
    on 30 test scenes, compared by thesislib.stats (the GN finds ``gain`` more edges per scene)."""
    rng = np.random.default_rng(seed)
    base = rng.poisson(3, (runs, 30, 3))
    gn = base.copy()
    gn[:, :, 0] += rng.poisson(max(gain, 0), (runs, 30))
    gn[:, :, 2] += rng.poisson(max(-gain, 0), (runs, 30))
    f1 = lambda c: [float(x) for x in f1_from_counts(c)]
    models = {"gn": gn, "baseline": base}
    comparison = compare_f1(gn, base).as_dict()
    scores = lambda c: RunScores(*[f1(c)] * 8, test_pred_boxes_no_fragments=None).as_dict()  # every field, typed
    arm = lambda c: ArmScores(f1(c), f1(c), f1(c), c.tolist()).as_dict()
    oracle = PredictorScores(10, {}, {}, {}, 30, 1.0, 0.8, 0.9).as_dict()
    return {"f1": {family: {k: scores(c) for k, c in models.items()}},
            "detection_trained": {family: {"arms": {"gn/gt": arm(base), "gn/detections": arm(gn)},
                                           "comparisons": {"gn_detections_vs_gt": comparison}}},
            "trivial": {family: {"pred": {"oracle": oracle}}},
            "comparisons": {family: {"f1_pred_boxes": comparison, "f1_gt_boxes": comparison,
                                     "gn_gt_vs_pred_boxes": comparison, "ceiling_vs_gn_pred_boxes": comparison}}}


def test_relationship_claims_follow_the_numbers():
    def verdict(metrics, where="§3.6, Fig 3.9"):
        metrics["f1"]["table"], metrics["comparisons"]["table"] = metrics["f1"]["bin"], metrics["comparisons"]["bin"]
        metrics["detection_trained"]["table"] = metrics["detection_trained"]["bin"]
        return {r["where"]: r for r in comparison_rows({"03_relationship_models": _record(metrics)}, {})}[where]

    assert verdict(_relationship_metrics(3))["verdict"].startswith("predicted boxes: agrees (effect +")
    gap = verdict(_relationship_metrics(3), "§3.6, Figs 3.9–3.10")  # GT boxes against predicted, the same runs
    assert gap["verdict"].startswith("`bin`: agrees") and "with GT boxes vs" in gap["ours"]
    assert verdict(_relationship_metrics(-3))["verdict"].startswith("predicted boxes: differs")
    assert "inconclusive" in verdict(_relationship_metrics(0))["verdict"]
    assert "exploratory" in verdict(_relationship_metrics(3, runs=1))["verdict"]  # a single run is no verdict
    ceiling = verdict(_relationship_metrics(3), "§3.6, the gap's causes")  # a test that can fail, unlike the gap
    assert ceiling["verdict"].startswith("perfect module − GN, `bin`: agrees") and set(ceiling["secondary"]) == {"`table`"}
    assert verdict(_relationship_metrics(3), "§3.6, Figs 3.9–3.10")["kind"] == "design"
    trained = verdict(_relationship_metrics(-3), "§3.6, the gap's causes: training boxes")
    # an F1 difference of -0.09 read on the ln-ratio scale (δ = ln 1.25): within ±δ
    assert trained["verdict"].startswith("ln(F1 of the GN trained on detections / on ground truth), `bin`: negligible")
    assert "trained on detections vs" in trained["ours"] and trained["kind"] == "beyond"
    assert set(trained["secondary"]) == {"`table`"}
    row = verdict(_relationship_metrics(3), "§3.6, Fig 3.10")
    assert "`table`" in row["ours"] and "AP (GT boxes)" in row["ours"] and "test F1 with predicted boxes" in row["ours"]


def test_vmrd_row_appears_with_a_vmrd_results_file():
    assert "§3.6, Fig 3.10 (VMRD)" not in {r["where"] for r in comparison_rows({}, {})}
    vmrd = _relationship_metrics(3, family="vmrd")
    rows = {r["where"]: r for r in comparison_rows({}, {"03_relationship_models-vmrd": _record(vmrd)})}
    row = rows["§3.6, Fig 3.10 (VMRD)"]
    assert "`vmrd`" in row["ours_full"] and row["ours"] == "—"
    assert row["verdict"].startswith("predicted boxes: agrees")
    # the simulated rows are untouched by it
    assert rows["§3.6, Fig 3.9"]["verdict"] == "no results file for 03_relationship_models"


def test_a_stale_results_file_is_named_not_fatal():
    rows = {r["where"]: r for r in comparison_rows({"06_vehicle_distances": _record({"best_val_mae_m": {}})}, {})}
    assert rows["§4.5, Table 4.2"]["ours"] == STALE and rows["§4.5, Table 4.2"]["verdict"] == STALE
    assert all(e["decisive"] is None for e in rows["§4.5, Table 4.2"]["earlier"])  # no earlier reading either


def test_a_full_result_made_by_older_code_is_provisional(tmp_path):
    """A committed full result whose modules have changed since is marked, naming them, and its
    verdict is provisional."""
    module = tmp_path / "thesislib" / "graphs" / "metrics.py"
    module.parent.mkdir(parents=True)
    module.write_text("x = 1\n")
    from thesislib.claims import older_code
    from thesislib.results import _file_hash

    record = {"provenance": {"code": {"thesislib/graphs/metrics.py": _file_hash(module)}}}
    assert older_code(record, tmp_path) is None
    module.write_text("x = 2\n")
    assert older_code(record, tmp_path) == "made by older code: graphs/metrics.py changed since"
    # a module merely loaded beside notebook 01's code (another topic's chapter object, the claims) is
    # not its code; a module its cells use is
    code = {"thesislib/binpicking/chapters.py": "0" * 16, "thesislib/claims.py": "0" * 16,
            "thesislib/graphs/synthetic.py": "0" * 16}
    assert older_code({"notebook": "01_graph_metrics", "provenance": {"code": code}}) == \
        "made by older code: graphs/synthetic.py changed since"
    lc = {"n": [5], "log10_c4": [6.0], "log10_c3": [4.8], "enumeration_agrees": True}
    full = {"01_graph_metrics": {"metrics": {"labelling_counts": lc}, "provenance": {}}}  # no hashes, no revision
    row = {r["where"]: r for r in comparison_rows({}, full)}["§3.3"]
    assert row["ours_full"].endswith("(made by code of unknown revision)") and row["verdict"].startswith("provisional: holds")


def test_the_comparison_page_shows_both_tables(repo):
    """The page once lost its directive in an edit and showed no table at all."""
    page = (repo / "book" / "thesis_vs_reproduction.md").read_text()
    for kind in ("reproduction", "design"):
        assert f"```{{thesis-comparison}}\n:kind: {kind}\n```" in page


# --------------------------------------------------------------------------- issue 45: verdicts a referee would sign

def _c(effect, low, high, verdict_said="inconclusive", n=5, confidence=0.95):
    return Comparison(effect, low, high, n, 40, verdict_said, "jackknife", confidence)


def test_every_revision_names_what_it_declared_and_the_commit_that_revised_it():
    import re
    import subprocess

    from thesislib.claims import DECLARED_WHEN, Declaration
    from thesislib.declarations import REVISIONS

    commit = re.compile(r"^([0-9a-f]{7}|issue \d+)$")
    revised = {c.key: c for c in all_claims() if c.revisions}
    assert set(revised) == set(REVISIONS) and all(c.revisions == REVISIONS[k] for k, c in revised.items())
    for claim in revised.values():
        assert all(isinstance(d, Declaration) for d in claim.revisions) and claim.primary is not None
        for d in claim.revisions:
            assert commit.match(d.revised_in) and (not d.since or commit.match(d.since)), (claim.key, d)
            assert d.measured and d.comparator and d.reason and "\n" not in d.reason
    # the revisions found in the chapters modules' history
    ahead = revised["learned_anticipates_onsets"].revisions
    assert [(d.revised_in, d.smallest_effect) for d in ahead] == [("1a270e9", 0.05), (REVISED_49, 0.2231)]
    assert "AP difference" in ahead[0].measured and ahead[1].comparator == "the distance module's TTC rule"
    counting = revised["module_counts_close_calls"].revisions
    assert [(d.revised_in, d.smallest_effect) for d in counting] == [("05e1f4e", None), (REVISED_49, 0.05)]
    assert "bottom-centre" in counting[1].measured and counting[1].primary is None  # today's files hold no such arm
    assert [d.revised_in for d in revised["better_graph_picks_better"].revisions] == ["05e1f4e", "c441913", REVISED_49]
    assert "matched on validation" in revised["better_graph_picks_better"].revisions[-1].measured
    views = revised["views_under_unseen_cameras"].revisions
    assert [d.revised_in for d in views] == ["05e1f4e", "e4028f4", REVISED_GATE]
    assert "without a gate" in views[-1].measured and views[-1].smallest_effect == 0.05
    assert [d.revised_in for d in revised["pixels_help_distance"].revisions] == ["242fa5d", "05e1f4e", "3e1f0ec"]
    assert [d.revised_in for d in revised["gap_not_only_detector"].revisions] == ["3e1f0ec", "fb20d8c"]
    # every primary that had intervals before 2026-12-16 says that its δ came after them ("no δ" → δ at 05e1f4e)
    no_delta_first = {key for key, c in revised.items()
                      if any(d.revised_in == "05e1f4e" and d.smallest_effect is None for d in c.revisions)}
    assert no_delta_first == {"gn_beats_baseline_bin", "gn_beats_baseline_table", "gn_beats_baseline_vmrd",
                              "spherical_beats_planar", "pixels_help_distance", "pixels_beyond_training",
                              "pixels_help_under_noise", "views_under_unseen_cameras", "module_counts_close_calls",
                              "better_graph_picks_better"}
    assert {c.key for c in all_claims() if c.primary is not None} - set(revised) == {"mix_closes_gap"}
    assert "05e1f4e" in DECLARED_WHEN and "before any full run" in DECLARED_WHEN and "post hoc" in DECLARED_WHEN
    named = {d.revised_in for c in revised.values() for d in c.revisions} | \
        {d.since for c in revised.values() for d in c.revisions if d.since}
    history = subprocess.run(["git", "log", "--format=%h", "--abbrev=7"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parents[1])
    if history.returncode == 0 and len(history.stdout.split()) > 100:  # a clone with its history
        known = set(history.stdout.split())
        assert {c for c in named if not c.startswith("issue")} <= known


def test_a_revised_claims_row_gives_every_reading_on_the_same_data():
    """Notebook 08's anticipation claim was first declared as an AP difference with δ = 0.05, revised
    to a ln AP ratio with δ = ln 1.25 after its first book run (1a270e9), then to the tie-breaking
    control as its comparator (issue 49): the row says today's verdict is post hoc, names the last
    revising commit, and reads each earlier declaration's comparison stored beside it."""
    from thesislib.traffic.result_types import OnsetScores

    onset = OnsetScores(0.8, 0.004, [0.7, 0.9], [0.003, 0.005]).as_dict()
    control = _c(0.1, -0.2, 0.4)  # against TTC-then-distance: not distinguished
    rule = _c(0.9, 0.5, 1.3)  # ln AP ratio against the TTC rule alone: ×2.5
    first = _c(0.002, 0.001, 0.003)  # AP points: far below 5 points
    metrics = {"anticipation": {"learned": {"1": onset}, "distance_module": {"1": onset}},
               "anticipation_base_rate": {"1": 0.001},
               "anticipation_comparisons": {"learned_vs_distance_module_1": rule.as_dict(),
                                            "learned_vs_ttc_then_distance_1": control.as_dict()},
               "anticipation_first_declared": first.as_dict()}
    row = {r["key"]: r for r in comparison_rows({"08_close_calls": _record(metrics)}, {})}["learned_anticipates_onsets"]
    assert row["primary"].verdict == "inconclusive" and row["post_hoc"] == REVISED_49
    first_read, rule_read = row["earlier"]
    assert first_read["declaration"].smallest_effect == 0.05 and first_read["decisive"].verdict == "negligible"
    assert first_read["decisive"].effect == first.effect  # the comparison the notebook stores as first declared
    assert rule_read["decisive"].verdict == "agrees" and rule_read["decisive"].effect == rule.effect
    assert f"post hoc (declared at {REVISED_49})" in row["verdict"] and "as declared until 1a270e9" in row["verdict"]
    assert row["verdict"].startswith("learned / the module's TTC then distance, ln AP ratio at 1 s: inconclusive")
    assert ": negligible (effect +0.002" in row["verdict"] and f"as declared until {REVISED_49}" in row["verdict"]
    # a claim never revised is not marked
    unrevised = {r["key"]: r for r in comparison_rows({}, {})}["mix_closes_gap"]
    assert unrevised["post_hoc"] is None and unrevised["earlier"] == []


def test_smaller_with_an_interval_reaching_zero_says_the_direction_is_not_established():
    from thesislib.claims import DIRECTION_OPEN, in_words, stated, verdict_words

    open_ = _c(0.05, -0.02, 0.2, "smaller")
    assert verdict(open_.low, open_.high, 0.03, 0.24) == "smaller"  # the rule is unchanged: H < Δ refutes the size
    for said in (stated(open_, "m"), in_words(open_, "D_d", "no-pixel", "m")):
        assert "not established" in said and "smaller" in said, said
    assert stated(open_, "m").endswith(DIRECTION_OPEN) and verdict_words(open_) == DIRECTION_OPEN
    assert verdict_words(open_, short=True) == "smaller, direction not established"
    closed = _c(0.1, 0.02, 0.2, "smaller")
    assert "not established" not in stated(closed, "m") + in_words(closed, "A", "B") and verdict_words(closed) == "smaller"
    assert "not distinguished at this scale" in in_words(_c(0.0, -0.1, 0.1), "A", "B")
    assert "indistinguishable" not in in_words(_c(0.0, -0.1, 0.1), "A", "B")


def test_a_direction_by_construction_is_judged_on_its_size_alone():
    """A perfect module cannot lose to the GN: an interval above 0 but not above δ is no evidence of
    a gap that matters. Today's rule (thesislib.stats.verdict) says "agrees" there; the claim says
    "inconclusive"."""
    from thesislib.claims import size_verdict
    from thesislib.profiles import chapter

    claim = chapter("03_relationship_models").claim("gap_not_only_detector")
    delta = claim.smallest_effect
    assert claim.direction_by_construction and delta == 0.03
    between = _c(0.05, 0.01, 0.09)  # 0 < L < δ
    assert verdict(between.low, between.high, delta) == "agrees"
    assert claim.judge(between).verdict == "inconclusive" == size_verdict(0.01, 0.09, delta)
    assert claim.judge(_c(0.08, 0.04, 0.12)).verdict == "agrees"  # L > δ: at least δ
    assert claim.judge(_c(0.01, 0.002, 0.02)).verdict == "negligible"  # H < δ
    assert claim.judge(_c(0.05, -np.inf, np.inf)).verdict == "inconclusive"
    assert claim.judge(_c(0.05, 0.01, 0.09, "exploratory", n=1)).verdict == "exploratory"
    # the row reads it so, beside the earlier reading by the general rule
    metrics = _relationship_metrics(3)
    metrics["comparisons"]["bin"]["ceiling_vs_gn_pred_boxes"] = between.as_dict()
    metrics["f1"]["table"], metrics["comparisons"]["table"] = metrics["f1"]["bin"], metrics["comparisons"]["bin"]
    metrics["detection_trained"]["table"] = metrics["detection_trained"]["bin"]
    row = {r["key"]: r for r in comparison_rows({"03_relationship_models": _record(metrics)}, {})}["gap_not_only_detector"]
    assert row["primary"].verdict == "inconclusive" and row["earlier"][0]["decisive"].verdict == "agrees"
    assert row["direction_by_construction"] and row["post_hoc"] == "fb20d8c"  # its latest revision: the threshold
    with pytest.raises(ValueError, match="direction_by_construction"):
        from thesislib.claims import Claim
        Claim(key="k", where="§", statement="s", thesis="t", direction_by_construction=True)


def test_the_family_size_counts_only_the_comparisons_with_a_verdict():
    """Notebook 07 leaves its single-run (exploratory) rows out of its Bonferroni family; the page's m
    once counted them (27 shown against the notebook's 21)."""
    import sys

    from thesislib.claims import family_size
    from thesislib.stats import family_confidence

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "book" / "_ext"))
    import companion  # noqa: E402

    from thesislib.traffic.chapters import VIEW_ARMS

    m = 21
    names = [f"{a}_vs_{b}_{t}" for a in VIEW_ARMS for b in VIEW_ARMS if a != b
             for t in ("seen", "unseen", "extrapolated")][:27]  # as notebook 07 names them
    family = {k: _c(0.01, -0.1, 0.1, confidence=family_confidence(m)) for k in names[:m]}
    family |= {k: _c(0.01, -0.1, 0.1, "exploratory", n=1) for k in names[m:]}
    assert family_size(family) == m and len(family) == 27
    text = nodes_text(companion.comparison._secondary_list(family, "m"))
    assert f"m = {m}," in text and "6 exploratory rows outside it" in text and "m = 27" not in text
    # notebook 07's row carries the same m
    arms, tests = ("rays_only", "planar", "spherical"), ("seen", "unseen", "extrapolated")
    errors = {a: {t: [1.0, 1.1] for t in tests} for a in arms}
    comparisons = {"gap_spherical_vs_planar_extrapolated": _c(0.1, 0.02, 0.2).as_dict()} | \
        {k: c.as_dict() for k, c in family.items()}
    record = {"07_spherical_distances": _record({"mae_m": errors, "mae_m_all_poses": errors,
                                                 "comparisons": comparisons})}
    row = {r["key"]: r for r in comparison_rows(record, {})}["views_under_unseen_cameras"]
    assert row["family_size"] == m and len(row["secondary"]) == 27


def nodes_text(nodes_list) -> str:
    return " ".join(n.astext() for n in nodes_list)
