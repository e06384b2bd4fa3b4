"""The thesis-vs-reproduction table is built from results files, and says what is missing."""

from thesislib.claims import CLAIMS, comparison_rows


def _record(metrics):
    return {"metrics": metrics}


def test_rows_for_every_claim_even_without_results():
    rows = comparison_rows({}, {})
    shown = [c for c in CLAIMS if not c.optional]
    assert len(rows) == len(shown) < len(CLAIMS)  # the VMRD row waits for a VMRD results file
    for claim, row in zip(shown, rows):
        expected = "not reproduced yet" if claim.ours is None else f"no results file for {claim.notebook}"
        assert row["verdict"] == expected and row["ours"] == "—"


def test_measured_claims_read_the_metrics_and_prefer_the_full_run():
    lc = {"n": [2, 3, 4, 5], "log10_c4": [0.6, 1.8, 3.6, 6.0], "log10_c3": [0.5, 1.4, 2.9, 4.8],
          "enumeration_agrees": True}
    sweep = lambda f1: {"rates": [0.0, 0.5], "thesis": {"f1": f1}}
    book = {"01_graph_metrics": _record({"labelling_counts": lc, "sweep_miss": sweep([1.0, 0.4]),
                                         "sweep_hallucination": sweep([1.0, 0.5])})}
    full = {"01_graph_metrics": _record({"labelling_counts": {**lc, "enumeration_agrees": False},
                                         "sweep_miss": sweep([1.0, 1.0]), "sweep_hallucination": sweep([1.0, 1.0])})}
    rows = {r["where"]: r for r in comparison_rows(book, {})}
    assert rows["§3.3"]["verdict"] == "agrees" and "10^6.00" in rows["§3.3"]["ours"]
    assert rows["§3.6, Figs 3.9–3.10"]["verdict"].startswith("agrees")
    rows = {r["where"]: r for r in comparison_rows(book, full)}
    assert rows["§3.3"]["verdict"] == "differs"  # the full run decides when there is one
    assert "DISAGREES" in rows["§3.3"]["ours_full"]
    assert rows["§3.6, Figs 3.9–3.10"]["verdict"] == "differs"


def test_distance_claims_follow_the_numbers():
    levels = ["0.0", "0.05", "0.4"]
    def record(pixels, no_pixel, sweep_pixels, sweep_boxes):
        return {"06_vehicle_distances": _record({
            "best_val_mae_m": {"pixels": pixels, "no_pixel": no_pixel},
            "noise_sweep": {"pixels": dict(zip(levels, sweep_pixels)), "no_pixel": dict(zip(levels, sweep_boxes))}})}

    def verdicts(rec):
        rows = {r["where"]: r for r in comparison_rows(rec, {})}
        return rows["§4.5, Table 4.2"]["verdict"], rows["§4.5, Fig 4.12"]["verdict"]

    # Table 4.2's verdict comes from thesislib.stats (unpaired runs, lower is better)
    table, sweep = verdicts(record([0.80, 0.81, 0.80, 0.81], [1.10, 1.11, 1.10, 1.12], [0.8, 0.9, 1.2], [1.0, 1.1, 1.5]))
    assert table.startswith("agrees (effect +0.302 m, 95 % interval [+0.285, +0.320], 4 vs 4 runs)") and sweep == "agrees"
    table, sweep = verdicts(record([0.9, 0.95], [1.1, 1.2], [0.8, 1.2, 1.2], [1.0, 1.1, 1.5]))
    assert table.startswith("inconclusive") and sweep == "partly"  # 2 + 2 runs cannot carry a verdict
    table, sweep = verdicts(record([1.30, 1.31, 1.32], [1.0, 1.01, 1.02], [1.3, 1.3, 1.6], [1.0, 1.1, 1.5]))
    assert table.startswith("differs") and sweep == "differs"
    assert verdicts(record([0.9], [1.1, 1.2], [0.8, 0.9, 1.2], [1.0, 1.1, 1.5]))[0].startswith("inconclusive")  # one run
    row = {r["where"]: r for r in comparison_rows(record([0.9], [1.1], [0.8, 0.9, 1.2], [1.0, 1.1, 1.5]), {})}["§4.5, Fig 4.12"]
    assert "lower at 3 of 3 levels" in row["ours"] and "k = 0.4: 1.20 vs 1.50 m" in row["ours"]


def test_spherical_claims_follow_the_numbers():
    def record(best_s, best_p, wins, of=4):
        counts = {"spherical": {"1": 100, "13": 8000}, "planar": {"1": 90, "13": 4000}}
        return {"05_spherical_disks": _record({"param_counts": counts, "best_p20_at_10s": {"spherical": best_s, "planar": best_p},
                                               "spherical_lower_at_budget": {"wins": wins, "of": of}})}

    def verdict(rec):
        return {r["where"]: r for r in comparison_rows(rec, {})}["§4.4, Fig 4.8"]["verdict"]

    assert verdict(record(7.0, 10.0, 4)) == "agrees"
    assert verdict(record(7.0, 10.0, 2)).startswith("partly")
    assert verdict(record(12.0, 10.0, 0)).startswith("differs")
    assert verdict(record(None, 10.0, 0)).startswith("undecided")
    rows = {r["where"]: r for r in comparison_rows(record(7.0, 10.0, 4), {})}
    assert rows["§4.4, Table 4.1"]["verdict"].startswith("partly") and "8,000 spherical" in rows["§4.4, Table 4.1"]["ours"]


def test_relationship_claims_follow_the_numbers():
    def record(gn_pred, base_pred, gn_gt=(0.5,), base_gt=(0.3,)):
        f1 = {"gn": {"val_pred_boxes": list(gn_pred), "val_gt_boxes": list(gn_gt)},
              "baseline": {"val_pred_boxes": list(base_pred), "val_gt_boxes": list(base_gt)}}
        return {"03_relationship_models": _record({"f1": {"bin": f1, "table": f1}})}

    def verdict(rec):
        return {r["where"]: r for r in comparison_rows(rec, {})}["§3.6, Fig 3.9"]["verdict"]

    # paired by seed through thesislib.stats: a steady +0.1 agrees, a mixed sign is inconclusive
    assert verdict(record([0.30, 0.36, 0.33], [0.20, 0.25, 0.22])).startswith("agrees (effect +0.107 F1")
    assert verdict(record([0.3, 0.35], [0.2, 0.25])).startswith("inconclusive")  # identical differences: no spread
    assert verdict(record([0.3, 0.2], [0.25, 0.22])).startswith("inconclusive")
    assert verdict(record([0.1], [0.2])).startswith("inconclusive")  # a single run is no verdict
    assert verdict(record([0.10, 0.12, 0.11], [0.30, 0.31, 0.33])).startswith("differs")
    row = {r["where"]: r for r in comparison_rows(record([0.3, 0.35], [0.2, 0.25]), {})}["§3.6, Fig 3.10"]
    assert "`table`" in row["ours"] and "0.300–0.350" in row["ours"]


def test_vmrd_row_appears_with_a_vmrd_results_file():
    f1 = {"gn": {"val_pred_boxes": [0.30, 0.32], "val_gt_boxes": [0.5, 0.6]},
          "baseline": {"val_pred_boxes": [0.20, 0.21], "val_gt_boxes": [0.4, 0.45]}}
    assert "§3.6, Fig 3.10 (VMRD)" not in {r["where"] for r in comparison_rows({}, {})}
    rows = {r["where"]: r for r in comparison_rows({}, {"03_relationship_models-vmrd": _record({"f1": {"vmrd": f1}})})}
    row = rows["§3.6, Fig 3.10 (VMRD)"]
    assert "`vmrd`" in row["ours_full"] and "0.300–0.320" in row["ours_full"] and row["ours"] == "—"
    assert row["verdict"].startswith("agrees")
    # the simulated rows are untouched by it
    assert rows["§3.6, Fig 3.9"]["verdict"] == "no results file for 03_relationship_models"
