"""The thesis-vs-reproduction table is built from results files, and says what is missing."""

import json

import numpy as np

from thesislib.binpicking.chapters import ArmScores, PredictorScores, RunScores
from thesislib.claims import STALE, all_claims, comparison_rows
from thesislib.results import jsonable
from thesislib.stats import compare, compare_f1, f1_from_counts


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


def test_distance_claims_follow_the_numbers():
    """Both Section 4.5 verdicts are thesislib.stats comparisons of D_d with its control arm, made
    from per-frame test errors as notebook 06 makes them."""
    rng = np.random.default_rng(0)
    pairs = rng.integers(1, 8, size=30)

    def record(gain, runs=3, levels=("0.00", "0.20", "0.40")):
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

    def verdicts(rec):
        rows = {r["where"]: r for r in comparison_rows(rec, {})}
        return rows["§4.5, Table 4.2"], rows["§4.5, Fig 4.12"]

    table, sweep = verdicts(record(0.3))
    assert table["verdict"].startswith("against the control arm: agrees (effect +0.3") and "3 runs" in table["verdict"]
    assert "control arm" in table["ours"] and "3, 3 and 3 runs" in table["ours"]
    assert sweep["verdict"].startswith("averaged over the noise levels: agrees") and "k = 0.40: 1.50 vs 1.50 m" in sweep["ours"]
    assert set(sweep["secondary"]) == {"k = 0.00", "k = 0.20", "k = 0.40"} and sweep["smallest_effect"] == 0.05
    assert table["thesis_effect"] == 0.2435 and table["primary"].thesis_effect == 0.2435
    assert table["verdict"].startswith("against the control arm: agrees") or "smaller" in table["verdict"]
    table, sweep = verdicts(record(-0.3))
    assert table["verdict"].startswith("against the control arm: differs") and ": differs" in sweep["verdict"]
    table, sweep = verdicts(record(0.0))
    assert "negligible" in table["verdict"] or "inconclusive" in table["verdict"]
    table, _ = verdicts(record(0.1))  # a real gain, but below the thesis's 0.24 m: "smaller"
    assert "smaller" in table["verdict"], table["verdict"]
    table, _ = verdicts(record(0.3, runs=1))
    assert "exploratory" in table["verdict"]  # one run carries no verdict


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
    assert trained["verdict"].startswith("GN trained on detections − on ground truth, `bin`: differs")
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
