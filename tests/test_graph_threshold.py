"""The detector score threshold chosen for the graph (``thesislib.binpicking.report.graph_threshold``,
issue 46): chosen by end-to-end relationship F1 on validation, not by box F1, ties to the box-F1
rule's threshold; a finished run scored again at another threshold equals a run scored there from
the start; and the detection-trained arms against the ground-truth-trained one on the scale of the
log of their F1 ratio, against a hand computation."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch
from scipy import stats as scipy_stats

from thesislib import jobs
from thesislib.binpicking import pipeline, report
from thesislib.binpicking.detection.detector import choose_score_threshold
from thesislib.binpicking.pipeline import ArmRuns, RelationSettings, detector_jobs, records_of, run_scores
from thesislib.binpicking.relations.arms import ground_truth_arms
from thesislib.binpicking.relations.protocol import (choose_graph_threshold, graph_grid, held_out_scores,
                                                     validation_sweep)
from thesislib.binpicking.relations.training import SceneRecord, with_detections
from thesislib.binpicking.report.scores import Detected
from thesislib.binpicking.result_types import GraphThreshold
from thesislib.results import jsonable
from test_report import _LeftOfOverlapping  # the stand-in relationship module of the report tests

torch.set_num_threads(1)


# --------------------------------------------------------------------------- the choice, pure


def test_the_highest_mean_over_runs_wins_whatever_the_box_f1_prefers():
    grid = [0.1, 0.3, 0.5]
    val_f1 = [[0.20, 0.40, 0.30], [0.30, 0.50, 0.20]]  # means 0.25, 0.45, 0.25
    chosen = choose_graph_threshold(grid, val_f1, reference=0.5)
    assert chosen["threshold"] == 0.3 and chosen["index"] == 1
    assert chosen["val_f1"] == pytest.approx(0.45)
    assert chosen["val_f1_by_threshold"] == pytest.approx([0.25, 0.45, 0.25])
    assert choose_graph_threshold(grid, [0.1, 0.2, 0.9])["threshold"] == 0.5  # one run: a row
    assert choose_graph_threshold(grid, [[np.nan, 0.2, 0.1]])["threshold"] == 0.3  # not finite: the worst
    with pytest.raises(ValueError, match="val_f1 must have shape"):
        choose_graph_threshold(grid, [[0.1, 0.2]])


def test_ties_go_to_the_threshold_nearest_the_box_f1_one_then_to_the_lower():
    grid = [0.2, 0.4, 0.6, 0.8]
    assert choose_graph_threshold(grid, [0.5, 0.5, 0.5, 0.1], reference=0.55)["threshold"] == 0.6
    assert choose_graph_threshold(grid, [0.5, 0.5, 0.5, 0.1], reference=0.25)["threshold"] == 0.2
    assert choose_graph_threshold(grid, [0.5, 0.5, 0.5, 0.1], reference=0.5)["threshold"] == 0.4  # equidistant
    # equal up to the float noise of a mean: still a tie
    noisy = [[0.1 + 0.2, 0.3, 0.0, 0.0], [0.3, 0.1 + 0.2, 0.0, 0.0]]
    assert choose_graph_threshold(grid, noisy, reference=0.4)["threshold"] == 0.4
    assert graph_grid(0.35) == [0.1, 0.2, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    assert graph_grid(0.3) == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]


def _validation_scene():
    """Objects A, B, C in a row (true edges A -> B -> C); the detector finds A and B at score 0.9, C
    only at 0.25, and at 0.25 too three stray boxes far to the right, which overlap nothing."""
    gt = np.array([[0, 0, 20, 20], [10, 0, 30, 20], [20, 0, 40, 20]], np.float32)
    stray = np.array([[60, 60, 68, 68], [80, 60, 88, 68], [100, 60, 108, 68]], np.float32)
    boxes = np.concatenate([gt[:2] + 0.5, gt[2:] + 0.5, stray])
    scores = np.array([0.9, 0.9, 0.25, 0.25, 0.25, 0.25], np.float32)
    record = SceneRecord(torch.zeros(1, 4, 4), torch.as_tensor(gt), np.array([[0, 1], [1, 2]]))
    return record, (boxes, scores)


def test_a_validation_set_where_box_f1_and_end_to_end_f1_prefer_different_thresholds_picks_the_latter():
    """The low threshold finds C (so the edge B -> C) and three stray boxes: box F1 3/4.5 against 2/2.5
    at the high one, so the box F1 prefers the high threshold; the stray boxes hold no predicted edge,
    so the edge F1 (1 against 2/3) prefers the low one, and the choice follows it."""
    record, found = _validation_scene()
    grid = [0.1, 0.3, 0.5, 0.7]
    by_box = choose_score_threshold([record.boxes.numpy()], [found], grid=grid)
    assert by_box["threshold"] == 0.3 and by_box["f1"] == pytest.approx(0.8)
    sweep = validation_sweep(_LeftOfOverlapping(), [record], [found], 128, grid)
    assert sweep["val_f1"] == pytest.approx([1.0, 2 / 3, 2 / 3, 2 / 3])
    chosen = choose_graph_threshold(grid, [sweep["val_f1"]], reference=by_box["threshold"])
    assert chosen["threshold"] == 0.1
    # each value is what held_out_scores records as val_f1 at that threshold
    low = with_detections([record], [found], 0.1)
    assert len(low[0].pred_boxes) == 6 and len(with_detections([record], [found], 0.3)[0].pred_boxes) == 2
    held = held_out_scores(_LeftOfOverlapping(), low, low, 128, "pred")
    assert held["val_f1"] == pytest.approx(sweep["val_f1"][0])


# --------------------------------------------------------------------------- the log-ratio comparison


def test_the_log_ratio_comparison_is_the_mean_of_each_runs_log_ratio_with_the_two_way_jackknife():
    better = np.array([[[2, 1, 1], [1, 0, 1], [3, 1, 0]], [[1, 1, 1], [2, 1, 0], [2, 0, 1]]], float)
    worse = np.array([[[1, 1, 1], [1, 1, 1], [1, 0, 2]], [[1, 2, 1], [1, 1, 1], [2, 1, 1]]], float)

    def f1(c):  # pooled over the scenes given
        tp, fp, fn = c.sum(0)
        return 2 * tp / (2 * tp + fp + fn)

    def run_value(r, scenes):
        return np.log(f1(better[r][scenes])) - np.log(f1(worse[r][scenes]))

    every = [0, 1, 2]
    per_run = np.array([run_value(r, every) for r in range(2)])
    # by hand: run 0 pools (6, 2, 2) against (3, 2, 4), run 1 (5, 2, 2) against (4, 4, 3)
    assert per_run[0] == pytest.approx(np.log(12 / 16) - np.log(6 / 12))
    assert per_run[1] == pytest.approx(np.log(10 / 14) - np.log(8 / 15))
    c = report.compare_f1_log_ratio(better, worse, smallest_effect=0.2)
    assert c.effect == pytest.approx(per_run.mean())
    item_outs = np.array([np.mean([run_value(r, [j for j in every if j != i]) for r in range(2)]) for i in every])
    run_outs = per_run[::-1]  # without run 0: run 1's value, and back
    jack = lambda x: (len(x) - 1) / len(x) * np.sum((x - x.mean()) ** 2)
    half = scipy_stats.t.ppf(0.975, 1) * np.sqrt(jack(item_outs) + jack(run_outs))
    assert (c.low, c.high) == pytest.approx((c.effect - half, c.effect + half))
    assert (c.n, c.items, c.method, c.confidence, c.dof) == (2, 3, "jackknife", 0.95, 1.0)
    assert c.smallest_effect == 0.2 and c.verdict in {"inconclusive", "agrees", "negligible", "differs", "smaller"}
    assert report.compare_f1_log_ratio(better[:1], worse[:1]).verdict == "exploratory"
    # a run with no true positive in one arm: the ratio is infinite, the interval unbounded; in both: ratio 1
    assert report.compare_f1_log_ratio(better, np.zeros_like(worse) + [0, 1, 1]).high == np.inf
    nothing = np.zeros_like(worse) + [0, 1, 1]
    assert report.compare_f1_log_ratio(nothing, nothing).effect == 0.0


def _arm(test, counts):
    return {"val_pred_boxes": [0.2] * len(counts), "test_pred_boxes": test, "test_gt_boxes": [0.4] * len(counts),
            "counts_pred": counts}


def test_the_mix_is_a_primary_of_its_own_on_the_first_family_and_each_claim_brings_its_delta():
    rng = np.random.default_rng(3)
    counts = lambda tp: np.stack([np.stack([rng.integers(tp, tp + 3, 12), rng.integers(2, 5, 12),
                                            rng.integers(2, 5, 12)], 1) for _ in range(3)]).tolist()
    arms = {"baseline/gt": _arm([0.2] * 3, counts(1)), "gn/gt": _arm([0.3] * 3, counts(2)),
            "baseline/detections": _arm([0.2] * 3, counts(1)), "gn/detections": _arm([0.3] * 3, counts(3)),
            "gn/mix": _arm([0.3] * 3, counts(3))}
    runs = ArmRuns(jobs={}, outputs={}, cached={}, scores={})
    runs.scores = {f: {name: [{"pred": {"val_f1": 0.2, "test_f1": 0.3, "counts": np.array(a["counts_pred"][k])},
                               "gt": {"test_f1": 0.4}} for k in range(3)] for name, a in arms.items()}
                   for f in ("bin", "table")}
    params = {"runs": 3, "detection_runs": 3, "mix_runs": 3, "baseline_detection_runs": 3}
    metrics = {"trivial": {f: {"pred": {"oracle": {"f1": 0.5}}} for f in ("bin", "table")},
               "detector": {"rgb": {f: {"obstructed_recall": 0.5, "ap50": 0.7} for f in ("bin", "table")}},
               "graph_threshold": {"bin": {"chosen": "end_to_end", "end_to_end": {"obstructed_recall": 0.61}}}}
    mix_delta = {"smallest_effect": 0.1, "thesis_effect": None}
    trained, headline = report.end_to_end_metrics(["bin", "table"], [runs], params,
                                                  {"smallest_effect": 0.22, "thesis_effect": None}, metrics,
                                                  effects_by_key={"gn_mix_vs_gt": mix_delta})
    bin_, table = trained["bin"]["comparisons"], trained["table"]["comparisons"]
    assert bin_["gn_detections_vs_gt"]["confidence"] == bin_["gn_mix_vs_gt"]["confidence"] == 0.95
    # each claim its own Bonferroni family: three on detections alone, one mix (at 95 %)
    on_detections = [bin_["baseline_detections_vs_gt"], table["gn_detections_vs_gt"], table["baseline_detections_vs_gt"]]
    assert all(c["confidence"] == pytest.approx(1 - 0.05 / 3) for c in on_detections)
    assert table["gn_mix_vs_gt"]["confidence"] == pytest.approx(0.95)
    assert bin_["gn_mix_vs_gt"]["smallest_effect"] == 0.1 and bin_["gn_detections_vs_gt"]["smallest_effect"] == 0.22
    assert all(c["scale"] == "log_ratio" for c in (*bin_.values(), *table.values()))
    expected = report.compare_f1_log_ratio(np.array(arms["gn/mix"]["counts_pred"]),
                                           np.array(arms["gn/gt"]["counts_pred"]), **mix_delta)
    assert bin_["gn_mix_vs_gt"]["effect"] == pytest.approx(expected.effect)
    assert (bin_["gn_mix_vs_gt"]["low"], bin_["gn_mix_vs_gt"]["high"]) == pytest.approx((expected.low, expected.high))
    assert headline["bin"]["obstructed_recall"] == 0.61 and headline["table"]["obstructed_recall"] == 0.5
    difference = report.detection_comparisons(arms, mix_delta, scale="difference")
    assert difference["gn_mix_vs_gt"]["scale"] == "difference"
    with pytest.raises(ValueError, match="scale must be one of"):
        report.detection_comparisons(arms, mix_delta, scale="ratio")


# --------------------------------------------------------------------------- the jobs, tiny and on the CPU

S, N, N_TRAIN, N_VAL = 64, 10, 6, 2


def _labels(k):
    boxes = np.array([[4, 4, 30, 30], [20, 20, 50, 50], [40, 8, 60, 28]], np.float32) + k
    return {"boxes": boxes, "edges": np.array([[0, 1], [1, 0], [1, 2]]), "tags": {},
            "physical_edges": None, "visible_pixels": np.array([50.0 + k, 500.0, 20.0]), "image_id": f"s{k}"}


def _detector_output(tmp_path):
    """A :func:`pipeline.detector_job` output for one family ``bin`` with 8-channel maps: each
    held-out scene's detections are its three objects and a stray box, at scores that the
    thresholds 0.3, 0.5 and 0.7 cut differently."""
    gen = torch.Generator().manual_seed(0)
    labels = [_labels(k) for k in range(N)]
    found = [(np.concatenate([l["boxes"] + 1.0, [[2, 40, 12, 60]]]).astype(np.float32),
              np.array([0.9, 0.6 - 0.05 * (k % 2), 0.4, 0.35], np.float32)) for k, l in enumerate(labels[N_TRAIN:])]
    held = [(l["boxes"][[1, 0]] + 0.5, np.array([0.8, 0.7], np.float32)) for l in labels[4:N_TRAIN]]
    result = {"maps_bin": torch.randn(N, 8, S // 8, S // 8, generator=gen).half().numpy(),
              **detector_jobs._found_arrays("bin_", found), **detector_jobs._found_arrays("held_bin_", held),
              "info": {"score_threshold": 0.5, "held_out_box_f1": {"threshold": 0.5, "f1": 0.8}},
              "labels": {"bin": labels}, "splits": {"bin": [N_TRAIN, N_TRAIN + N_VAL, N]}}
    return jobs.write_output(tmp_path / "detector_job-fake", result, {})


PARAMS = {"families": "bin", "width": 4, "margin": 2.0, "iterations": 3, "imbalance": "ratio", "seed": 0,
          "checkpoints": 1, "image_size": S, "fragment_pixels": 100, "device": "cpu"}


def _notebook(root):
    return SimpleNamespace(jobs=root, run_jobs=lambda planned: jobs.run_mapping(planned, root))


def test_a_run_scored_again_at_a_threshold_equals_a_run_scored_there_from_the_start(tmp_path):
    folder = _detector_output(tmp_path)
    nb = _notebook(tmp_path / "jobs")
    settings = RelationSettings("gn", 4, 2.0, 3, "ratio", 0, checkpoints=1)
    spec = pipeline.relation_spec(PARAMS, folder, "bin", settings)
    assert "score_threshold" not in spec  # the key a run always had
    at_start = jobs.Job(pipeline.relation_job, pipeline.relation_spec(PARAMS, folder, "bin", settings,
                                                                      score_threshold=0.3))
    main = ArmRuns.run({"bin": {"gn/gt": [jobs.Job(pipeline.relation_job, spec)]}}, nb)
    direct = jobs.run([at_start], nb.jobs)[0]
    assert main.score_threshold("bin", "gn/gt") == 0.5 and direct["score_threshold"] == 0.3
    for name, value in direct["model"].items():  # the training does not depend on the threshold
        assert torch.equal(value, main.outputs["bin"]["gn/gt"][0]["model"][name])
    assert main.rescoring({"bin": 0.5}, nb.jobs) == {}  # already there: nothing to run
    again = main.at_threshold({"bin": 0.3}, nb)
    assert again.score_threshold("bin", "gn/gt") == 0.3
    ours, theirs = again.scores["bin"]["gn/gt"][0], run_scores(direct)
    assert set(ours) == set(theirs) == {"pred", "gt", "pred_no_fragments"}
    for boxes in theirs:
        assert np.array_equal(ours[boxes]["counts"], theirs[boxes]["counts"])
        assert {k: v for k, v in ours[boxes].items() if k != "counts"} == \
            {k: v for k, v in theirs[boxes].items() if k != "counts"}
    # the sweep's values are the val_f1 a run records at each threshold
    sweep = nb.run_jobs(main.sweeps({"bin": [0.3, 0.5]}, nb.jobs))["bin"][0]
    assert sweep["val_f1"] == pytest.approx([theirs["pred"]["val_f1"], main.scores["bin"]["gn/gt"][0]["pred"]["val_f1"]])
    with pytest.raises(ValueError, match="only a run trained on ground-truth boxes"):
        pipeline.rescore_job({"run": {**spec, "settings": {**spec["settings"], "training": "mix"}},
                              "model": "x", "score_threshold": 0.3})


def test_the_glue_records_both_thresholds_and_rebuilds_every_run_and_record_at_the_chosen_one(tmp_path):
    folder = _detector_output(tmp_path)
    nb = _notebook(tmp_path / "jobs")
    planned = pipeline.arm_runs({**PARAMS, "runs": 2}, folder, ground_truth_arms(), curves=False)
    main = ArmRuns.run(planned, nb)
    output = jobs.read_output(folder)
    records = {"bin": records_of(output, "bin")}
    detected = Detected(records={"rgb": records}, fragments={"bin": None}, info={"rgb": dict(output["info"])})
    for rule in ("end_to_end", "box_f1"):
        graph = report.graph_thresholds(main, detected, {"score_threshold": None, "graph_threshold": rule}, nb)
        g = graph.info["bin"]
        # chosen from both models on ground-truth boxes, each model's mean over its runs weighted equally
        assert g["chosen_from"] == ["gn/gt", "baseline/gt"] and set(g["val_f1_by_threshold_runs"]) == set(g["chosen_from"])
        per_model = [np.mean(v, axis=0) for v in g["val_f1_by_threshold_runs"].values()]
        assert g["end_to_end"]["threshold"] == choose_graph_threshold(g["grid"], per_model, 0.5)["threshold"]
        assert g["val_f1_by_threshold"] == pytest.approx(list(np.mean(per_model, axis=0)))
        best = g["grid"].index(g["end_to_end"]["threshold"])
        assert g["val_f1_by_threshold"][best] == pytest.approx(max(g["val_f1_by_threshold"]))
        assert g["box_f1"]["threshold"] == 0.5 and g["runs"] == 2 and g["arm"] == "gn/gt"
        gn_at_half = np.mean([r[g["grid"].index(0.5)] for r in g["val_f1_by_threshold_runs"]["gn/gt"]])
        assert g["box_f1"]["val_end_to_end_f1"] == pytest.approx(gn_at_half)  # the record shows the GN's numbers
        assert g["chosen"] == rule and graph.thresholds["bin"] == g[rule]["threshold"] == g["threshold"]
        t = graph.thresholds["bin"]
        assert graph.records["bin"]["score_threshold"] == t
        assert all(np.array_equal(r.pred_boxes, b[s >= t])
                   for r, (b, s) in zip(graph.records["bin"]["test"], records["bin"]["detections"]["test"]))
        assert {graph.main.score_threshold("bin", a, k) for a in ("gn/gt", "baseline/gt") for k in range(2)} == {t}
        gn = [s["pred"]["test_f1"] for s in graph.main.scores["bin"]["gn/gt"]]
        assert g[rule]["end_to_end_f1"] == pytest.approx(np.mean(gn))
        assert g["given"] is None
        GraphThreshold.from_dict(jsonable(g))  # the typed view reads it back
    given = report.graph_thresholds(main, detected, {"score_threshold": 0.7}, nb)
    assert given.info["bin"]["chosen"] == "given" and given.thresholds["bin"] == 0.7
    assert given.info["bin"]["given"]["threshold"] == 0.7
    with pytest.raises(ValueError, match="graph_threshold must be one of"):
        report.graph_thresholds(main, detected, {"score_threshold": None, "graph_threshold": "ap"}, nb)
    show = report.graph_threshold_table(given.info)
    assert "**(chosen)**" in show and show.count("\n") == 4  # header, rule, three rules
