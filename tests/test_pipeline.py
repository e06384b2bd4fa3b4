"""Notebook 03's experiment as jobs (``thesislib.binpicking.pipeline``), which notebook 09 reads:
a detector job's records read back as the scenes they came from, one relationship run trained
once and read back with the same numbers, the ablation's full model sharing the main runs' jobs,
and settings refused before any work."""

import numpy as np
import pytest
import torch

from thesislib import jobs
from thesislib.binpicking import pipeline
from thesislib.binpicking.pipeline import detector_jobs, relation_jobs
from thesislib.binpicking.pipeline import (RelationSettings, ablation_runs, detector_slices, fragment_masks,
                                           main_runs, records_of, split_family, fragments_in_test)

S = 64
N, N_TRAIN, N_VAL = 10, 6, 2  # scenes, training scenes, validation scenes (the rest test)


def _labels(k):
    boxes = np.array([[4, 4, 30, 30], [20, 20, 50, 50], [40, 8, 60, 28]], np.float32) + k
    return {"boxes": boxes, "edges": np.array([[0, 1], [1, 0]]), "tags": {"edge_in_two_cycle": [True, True]},
            "physical_edges": None, "visible_pixels": np.array([50.0 + k, 500.0, 20.0]), "image_id": f"s{k}"}


def _detector_output(tmp_path):
    """What :func:`pipeline.detector_job` writes for one family ``bin``, with 8-channel maps."""
    gen = torch.Generator().manual_seed(0)
    labels = [_labels(k) for k in range(N)]
    found = [(l["boxes"][: 1 + k % 3] + 1.0, np.linspace(0.9, 0.3, 1 + k % 3).astype(np.float32))
             for k, l in enumerate(labels[N_TRAIN:])]
    held = [(l["boxes"][[1, 0]] + 0.5, np.array([0.8, 0.7], np.float32)) for l in labels[HELD:N_TRAIN]]
    result = {"maps_bin": torch.randn(N, 8, S // 8, S // 8, generator=gen).half().numpy(),
              **detector_jobs._found_arrays("bin_", found), **detector_jobs._found_arrays("held_bin_", held),
              "info": {"score_threshold": 0.5}, "labels": {"bin": labels},
              "splits": {"bin": [N_TRAIN, N_TRAIN + N_VAL, N]}}
    return jobs.write_output(tmp_path / "detector_job-fake", result, {}), found


HELD = 4  # training scenes 4 and 5 are held out from the detector; 0-3 are its training scenes


def _fold_outputs(tmp_path, folds=2):
    """What :func:`pipeline.fold_detector_job` writes for each fold of the training scenes 0-3:
    scene k's detections are its objects 0 and 2, shifted, and a stray box, at scores that the
    fold's own threshold (0.6 + 0.1 fold) cuts differently."""
    out = []
    for fold in range(folds):
        scenes = pipeline.fold_scenes(range(HELD), fold, folds)
        found = [(np.concatenate([_labels(k)["boxes"][[0, 2]] + 0.5, [[0, 0, 3, 3]]]).astype(np.float32),
                  np.array([0.9, 0.65, 0.95], np.float32)) for k in scenes]
        result = {"scenes_bin": np.array(scenes), **detector_jobs._found_arrays("bin_", found),
                  "info": {"score_threshold": 0.6 + 0.1 * fold}}
        out.append(jobs.write_output(tmp_path / f"fold_job-{fold}", result, {}))
    return out


def test_folds_split_the_detectors_training_scenes():
    fit = range(0, 7)
    folds = [pipeline.fold_scenes(fit, k, 3) for k in range(3)]
    assert folds == [[0, 3, 6], [1, 4], [2, 5]]
    assert sorted(sum(folds, [])) == list(fit)


def test_training_records_take_each_scenes_boxes_from_a_detector_that_never_saw_it(tmp_path):
    folder, _ = _detector_output(tmp_path)
    folds = [jobs.read_output(f) for f in _fold_outputs(tmp_path)]
    output = jobs.read_output(folder)
    records = pipeline.detected_training_records(output, folds, "bin")
    # fold 0 (scenes 0, 2) keeps scores >= 0.6: three boxes; fold 1 (scenes 1, 3) keeps >= 0.7: two
    assert [len(r.boxes) for r in records] == [3, 2, 3, 2, 2, 2]
    for k in (0, 2):  # boxes: object 0, object 2, a stray box; the true edges 0->1, 1->0 lose object 1
        assert np.array_equal(records[k].boxes.numpy()[:2], _labels(k)["boxes"][[0, 2]] + 0.5)
        assert records[k].edges.tolist() == []
    for k in (4, 5):  # held out from every detector: the headline's boxes (objects 1, 0) and labels
        assert np.array_equal(records[k].boxes.numpy(), _labels(k)["boxes"][[1, 0]] + 0.5)
        assert sorted(records[k].edges.tolist()) == [[0, 1], [1, 0]]  # 0->1 becomes box 1 -> box 0, and back
    assert all(torch.equal(r.features, torch.from_numpy(output["maps_bin"][k])) for k, r in enumerate(records))
    with pytest.raises(ValueError, match="no cross-fitted detections"):
        pipeline.detected_training_records(output, folds[:1], "bin")


def test_a_run_that_learns_from_detections_needs_the_folds_and_trains_on_them(tmp_path):
    folder, _ = _detector_output(tmp_path)
    settings = RelationSettings("gn", 4, 2.0, 3, "ratio", 0, training="detections")
    with pytest.raises(ValueError, match="needs the fold detectors"):
        pipeline.relation_spec(PARAMS, folder, "bin", settings)
    spec = pipeline.relation_spec(PARAMS, folder, "bin", settings, _fold_outputs(tmp_path))
    assert spec["settings"]["training"] == "detections" and len(spec["folds"]) == 2
    gt, detected = jobs.run([_job(folder, checkpoints=0), jobs.Job(pipeline.relation_job, spec)], tmp_path / "jobs")
    assert gt["pos_weight"] != detected["pos_weight"]  # other pairs, other labels
    with pytest.raises(ValueError, match="training must be one of"):
        RelationSettings("gn", 4, 2.0, 3, "ratio", 0, training="boxes")


def test_records_read_back_as_the_scenes_and_detections_they_came_from(tmp_path):
    folder, found = _detector_output(tmp_path)
    records = records_of(jobs.read_output(folder), "bin")
    assert [len(records[s]) for s in ("train", "val", "test")] == [N_TRAIN, N_VAL, N - N_TRAIN - N_VAL]
    detections = records["detections"]["val"] + records["detections"]["test"]
    for k, r in enumerate(records["val"] + records["test"]):
        boxes, scores = found[k]
        assert np.array_equal(r.pred_boxes, boxes[scores >= 0.5])  # kept from the score threshold
        assert np.array_equal(r.boxes.numpy(), _labels(N_TRAIN + k)["boxes"])
        assert np.array_equal(detections[k][0], boxes) and np.array_equal(detections[k][1], scores)
    assert records["train"][0].tags == {"edge_in_two_cycle": [True, True]}
    # fragments: under 100 visible pixels at 256 x 256, which is 6.25 at 64 x 64
    assert [f.tolist() for f in fragments_in_test(records, 100, S)] == [[False, False, False]] * 2
    assert [f.tolist() for f in fragments_in_test(records, 1000, S)] == [[True, False, True]] * 2


def _job(folder, **settings):
    base = dict(kind="gn", width=4, margin=2.0, iterations=3, imbalance="ratio", seed=0, checkpoints=1)
    return jobs.Job(pipeline.relation_job, {"records": str(folder), "family": "bin",
                                            "settings": {**base, **settings}, "image_size": S,
                                            "fragment_pixels": 100, "device": "cpu"})


def test_a_relationship_run_trains_once_and_reads_back_the_same_numbers(tmp_path, monkeypatch):
    folder, _ = _detector_output(tmp_path)
    job = _job(folder)
    first = jobs.run([job], tmp_path / "jobs", jobs.Executor("submitit-debug"))[0]
    calls = []
    monkeypatch.setattr(relation_jobs, "train_with_curves", lambda *a, **k: calls.append(1))
    again = jobs.run([job], tmp_path / "jobs", jobs.Executor("submitit-debug"))[0]
    assert calls == []  # read from its folder, not trained again
    for boxes in ("pred", "gt", "pred_no_fragments"):
        assert pipeline.run_scores(again)[boxes]["test_f1"] == pipeline.run_scores(first)[boxes]["test_f1"]
        assert np.array_equal(again[f"counts_{boxes}"], first[f"counts_{boxes}"])
        assert again[f"counts_{boxes}"].shape == (N - N_TRAIN - N_VAL, 3)
    assert again["curves"]["iterations"] == [0, 3]
    model = pipeline.model_of(again, job.spec["settings"], "cpu", in_channels=8)
    for name, value in model.state_dict().items():
        assert torch.equal(value, first["model"][name])


def test_a_run_without_a_curve_trains_the_same_model_as_the_one_with_it(tmp_path):
    """Curves only evaluate: with or without them, the same seed gives the same weights."""
    folder, _ = _detector_output(tmp_path)
    with_curve, without = jobs.run([_job(folder), _job(folder, checkpoints=0)], tmp_path / "jobs")
    assert "curves" not in without and without["seconds"] > 0
    for name, value in with_curve["model"].items():
        assert torch.equal(value, without["model"][name])


PARAMS = {"families": "bin,table", "ablation_family": "bin", "width": 4, "margin": 2.0, "iterations": 3,
          "ablation_iterations": 3, "imbalance": "ratio", "seed": 0, "checkpoints": 1, "runs": 2,
          "image_size": S, "fragment_pixels": 100, "device": "cpu"}


def test_the_ablations_full_model_is_the_main_runs_job_when_the_iterations_agree(tmp_path):
    from thesislib.binpicking.report import ABLATION_VARIANTS

    main = main_runs(PARAMS, tmp_path)
    assert list(main)[:4] == [("bin", "gn", 0), ("bin", "gn", 1), ("bin", "baseline", 0), ("bin", "baseline", 1)]
    assert len({j.key() for j in main.values()}) == 8
    runs = {None: 3, "all": 1}
    same = ablation_runs(PARAMS, tmp_path, ABLATION_VARIANTS, runs)
    full = (("intersection", True, True), None)
    assert [same[(*full, k)].key() == main[("bin", "gn", k)].key() for k in range(2)] == [True, True]
    assert same[(*full, 2)].spec["settings"]["checkpoints"] == 0  # no main run 2: its own job, no curve
    assert next(iter(same))[1] == "all"  # the longest runs first
    assert len(same) == 8 * 3 + 1
    other = ablation_runs({**PARAMS, "ablation_iterations": 2}, tmp_path, ABLATION_VARIANTS, runs)
    assert all(other[(*full, k)].key() not in {j.key() for j in main.values()} for k in range(3))
    assert other[(*full, 0)].spec["settings"]["checkpoints"] == 0


@pytest.mark.parametrize("change, message", [
    ({"kind": "vmrn"}, "kind must be one of"), ({"pairs": "some"}, "pairs must be one of"),
    ({"edge_box": "box"}, "edge_box must be one of"), ({"imbalance": "log"}, "imbalance must be one of"),
    ({"kind": "baseline", "message_passing": False}, "the GN's switches"), ({"iterations": 0}, "iterations"),
])
def test_bad_settings_are_refused_naming_the_field(change, message):
    base = dict(kind="gn", width=4, margin=2.0, iterations=3, imbalance="ratio", seed=0)
    with pytest.raises(ValueError, match=message):
        RelationSettings(**{**base, **change})


def test_splits_and_fragments():
    images = torch.zeros(N, 3, S, S, dtype=torch.uint8)
    labels = [{"boxes": np.array([[4, 4, 30, 30]], np.float32), "edges": np.zeros((0, 2), np.int64),
               "visible_pixels": np.array([50 + k])} for k in range(N)]
    family = split_family(images, labels, N - 4, 2)
    assert (family["train"], family["val"], family["test"]) == (slice(0, 6), slice(6, 8), slice(8, None))
    fit, held = detector_slices({"bin": family}, 2)
    assert fit["bin"] == range(0, 4) and held["bin"] == slice(4, 6)
    fit, held = detector_slices({"bin": family}, 100)  # the detector keeps at least one training scene
    assert fit["bin"] == range(0, 1)
    masks = fragment_masks({"bin": family}, 55, 256)
    assert [m.tolist() for m in masks["bin"][:7]] == [[True]] * 5 + [[False]] * 2
    family["labels"][0]["visible_pixels"] = None
    assert fragment_masks({"bin": family}, 55, 256) is None
