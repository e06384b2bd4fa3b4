"""Notebook 03's arms come from one table (thesislib.binpicking.relations.arms.ARMS): the pipeline
plans them, the report scores and compares them, and a row added to the table is planned, scored
and compared with no other edit (CONTRIBUTING: "Add an arm")."""

import numpy as np
import pytest

from thesislib.binpicking import pipeline, report
from thesislib.binpicking.chapters import RELATIONSHIP_MODELS
from thesislib.binpicking.pipeline import ArmRuns
from thesislib.binpicking.relations import arms as arm_table
from thesislib.binpicking.relations.arms import ARMS, Arm, arm, detection_arms, ground_truth_arms

PARAMS = {"families": "bin,table", "ablation_family": "bin", "width": 4, "margin": 2.0, "iterations": 3,
          "ablation_iterations": 3, "imbalance": "ratio", "seed": 0, "checkpoints": 1, "runs": 3,
          "detection_runs": 2, "mix_runs": 1, "baseline_detection_runs": 2, "image_size": 64, "fragment_pixels": 100, "device": "cpu"}


def test_the_table_names_each_arm_once_and_counts_its_seeds_with_a_parameter_of_notebook_03():
    names = [a.name for a in ARMS]
    assert len(set(names)) == len(names) and {"gn/gt", "baseline/gt", "gn/detections"} <= set(names)
    assert all(a.runs in RELATIONSHIP_MODELS.params for a in ARMS)
    assert all(x in RELATIONSHIP_MODELS.params for a in ARMS for x in a.exploratory_below if isinstance(x, str))
    assert set(ground_truth_arms()) | set(detection_arms()) == set(ARMS)
    assert arm("gn/mix").training == "mix"
    with pytest.raises(ValueError, match="arm must be one of"):
        arm("gn/depth")
    with pytest.raises(ValueError, match="training must be one of gt, detections, mix"):
        Arm("gn", "depth")


def test_the_pipeline_plans_every_arm_of_the_table_with_its_seeds_and_nothing_else(tmp_path):
    planned = pipeline.arm_runs(PARAMS, tmp_path / "records", ARMS, fold_folders=[tmp_path / "f0", tmp_path / "f1"])
    assert list(planned) == ["bin", "table"]
    for family, by_arm in planned.items():
        assert set(by_arm) == {a.name for a in ARMS}
        for name, jobs in by_arm.items():
            a = arm(name)
            assert len(jobs) == PARAMS[a.runs]
            settings = [job.spec["settings"] for job in jobs]
            assert {s["kind"] for s in settings} == {a.model} and {s["training"] for s in settings} == {a.training}
            assert [s["seed"] for s in settings] == list(range(PARAMS[a.runs]))  # run k pairs with run k
            assert all((s["checkpoints"] > 0) == a.curves for s in settings)
            assert all(("folds" in job.spec) == a.learns_from_detections for job in jobs)
            assert all(job.spec["family"] == family for job in jobs)
    # the main runs notebook 09 reads are the ground-truth arms' jobs, key for key
    main = pipeline.main_runs(PARAMS, tmp_path / "records")
    flat = {job.key() for by_arm in pipeline.arm_runs(PARAMS, tmp_path / "records", ground_truth_arms()).values()
            for jobs in by_arm.values() for job in jobs}
    assert flat == {job.key() for job in main.values()}


def _runs(arms, seeds):
    rng = np.random.default_rng(0)
    score = lambda: {"pred": {"val_f1": float(rng.random()), "test_f1": 0.2, "counts": rng.integers(1, 5, (6, 3))},
                     "gt": {"test_f1": 0.4}}
    return ArmRuns(jobs={}, outputs={}, cached={},
                   scores={"bin": {a: [score() for _ in range(seeds[a])] for a in arms}})


def test_a_row_added_to_the_table_is_scored_and_compared_with_no_other_edit(monkeypatch):
    extra = Arm("baseline", "mix", runs="mix_runs", exploratory_below=(2, "detection_runs"))
    monkeypatch.setattr(arm_table, "ARMS", ARMS + (extra,))
    params = {**PARAMS, "mix_runs": 2}
    assert extra in detection_arms()
    seeds = {"baseline/gt": 3, "gn/gt": 3, "gn/detections": 2, "baseline/detections": 2, "gn/mix": 2, "baseline/mix": 2}
    main, trained = _runs(["baseline/gt", "gn/gt"], seeds), _runs(list(seeds)[2:], seeds)
    metrics = {"trivial": {"bin": {"pred": {"oracle": {"f1": 0.5}}}},
               "detector": {"rgb": {"bin": {"obstructed_recall": 0.5, "ap50": 0.7}}}}
    out, headline = report.end_to_end_metrics(["bin"], [main, trained], params,
                                              {"smallest_effect": 0.03, "thesis_effect": None}, metrics)
    assert list(out["bin"]["arms"])[-1] == "baseline/mix"
    assert "baseline_mix_vs_gt" in out["bin"]["comparisons"]
    assert out["bin"]["comparisons"]["baseline_mix_vs_gt"]["verdict"] != "exploratory"
    assert report.exploratory_arms({**params, "mix_runs": 1}) == ("gn/mix", "baseline/mix")  # below its rule
    assert pipeline.arm_runs(params, "records", detection_arms(), ["f0"])["bin"]["baseline/mix"][0].spec[
        "settings"]["training"] == "mix"


def test_the_plan_refuses_an_arm_named_twice_and_detections_without_fold_detectors(tmp_path):
    with pytest.raises(ValueError, match="arms must name each arm once"):
        pipeline.arm_runs(PARAMS, tmp_path, ARMS + (ARMS[1],), fold_folders=[tmp_path])
    with pytest.raises(ValueError, match="fold_folders: an arm that learns from detections"):
        pipeline.arm_runs(PARAMS, tmp_path, detection_arms())
    main = _runs(["gn/gt"], {"gn/gt": 2})
    with pytest.raises(ValueError, match="runs must hold each arm once"):
        report.family_arms("bin", main, main)
