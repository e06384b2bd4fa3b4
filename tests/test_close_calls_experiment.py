"""Notebook 08's steps (``thesislib.traffic.close_calls.experiment``), what it reports of them
(``report``) and its figures (``figures``), on small hand-made inputs: the simulator, the jobs and the
estimators are stood in for where they would take minutes."""

from types import SimpleNamespace

import numpy as np
import pytest

from thesislib.stats import Comparison, family_confidence
from thesislib.traffic.close_calls import experiment, figures, report
from thesislib.traffic.close_calls.pipeline import ESTIMATORS

PARAMS = {"seed": 2, "seconds": 36.0, "workers": 1, "ttc_s": 1.5, "flow_per_lane_h": 500.0, "risky_rate": 0.1,
          "n_train_sequences": 3, "n_val_sequences": 1, "n_test_sequences": 10, "runs": 2, "k_noise": 0.1,
          "noise_draws": 2, "train_stride": 5}


def _traffic(vehicles: int, frames: int):
    return SimpleNamespace(present=np.ones((frames, vehicles), bool), times=np.arange(frames) / 10.0, paths=[])


def _splits(events_of: dict[str, list[list[str]]]) -> experiment.Splits:
    """Splits of sequences with 3 vehicles over 10 frames, 2 detections a frame, and the true close
    calls ``events_of[split][sequence]`` (their kinds)."""
    sequences = {name: [(_traffic(3, 10), {"frame": np.repeat(np.arange(10), 2)}) for _ in seqs]
                 for name, seqs in events_of.items()}
    truths = {name: [[{"kind": kind, "xy": [0.0, 0.0], "ttc_min": 1.0} for kind in kinds] for kinds in seqs]
              for name, seqs in events_of.items()}
    hours = {name: len(seqs) * 36.0 / 3600 for name, seqs in events_of.items()}
    return experiment.Splits(sequences, {name: None for name in events_of}, truths, hours)


def test_the_splits_are_simulated_from_three_seeds_and_their_truth_kept_in_sequence_order(monkeypatch, tmp_path):
    from thesislib.traffic.sim import sequences as sim

    made = []

    def generate(n, seed, seconds, root, workers, camera, progress, **traffic):
        made.append((n, seed, seconds, traffic))
        return tmp_path / f"seed{seed}"

    monkeypatch.setattr(sim, "generate_sequences", generate)
    monkeypatch.setattr(sim, "load_sequence", lambda folder, i: (SimpleNamespace(name=(folder.name, i)), {}))
    monkeypatch.setattr(sim, "pair_truth", lambda traffic: None)
    monkeypatch.setattr(sim, "true_events", lambda traffic, truth, camera, ttc_s: [traffic.name, ttc_s])
    splits = experiment.simulate_splits(PARAMS, "camera", tmp_path)
    traffic = {"flow_per_lane_h": 500.0, "risky_rate": 0.1}
    assert made == [(3, 6, 36.0, traffic), (1, 7, 36.0, traffic), (10, 8, 36.0, traffic)]  # seeds 3 * seed + k
    assert list(splits.sequences) == list(experiment.SPLITS) and len(splits.sequences["test"]) == 10
    # the test split's ten sequences are cut by two jobs of eight and two: each keeps its own truth
    assert splits.truths["test"] == [[("seed8", i), 1.5] for i in range(10)]
    assert splits.truths["train"] == [[("seed6", i), 1.5] for i in range(3)]
    assert splits.hours == {"train": 0.03, "validation": 0.01, "test": 0.1}
    assert experiment.sequence_count(PARAMS, "validation") == 1


def test_the_modules_are_the_jobs_of_every_seed_and_say_what_they_learned(monkeypatch):
    import thesislib.jobs

    splits = _splits({"train": [[], []], "validation": [[]], "test": [[]]})
    splits.folders.update(train="train-folder", validation="val-folder")
    planned = {}
    monkeypatch.setattr(experiment, "training_pairs", lambda seqs, stride, size: _Pairs(5 * len(seqs), 7 * len(seqs)))
    monkeypatch.setattr(experiment, "planned_seeds", lambda params, train, val, size: planned.update(
        train=train, validation=val) or ["seed 0", "seed 1"])
    histories = [{"best_val_mae_m": 1.234, "best_epoch": 3, "seconds": 9.0},
                 {"best_val_mae_m": 2.0, "best_epoch": 1, "seconds": 8.0}]
    monkeypatch.setattr(thesislib.jobs, "run", lambda jobs, root, executor, device: [
        {"state": job, "history": h} for job, h in zip(jobs, histories)])
    monkeypatch.setattr(experiment, "module_of", lambda done, size, device: (done["state"], device))
    nb = SimpleNamespace(jobs="root", executor=None, device="cpu")
    modules = experiment.distance_modules(PARAMS, splits, (64, 48), nb)
    assert planned == {"train": ("train-folder", 2), "validation": ("val-folder", 1)}
    assert modules.trained == [("seed 0", "cpu"), ("seed 1", "cpu")]
    assert modules.metrics() == {"train_pairs": 10, "val_mae_m": [1.234, 2.0], "best_epoch": [3, 1],
                                 "seconds": [9.0, 8.0]}
    assert modules.summary() == ("10 training pairs in 14 frames; validation error of the closest distance per run: "
                                 "1.23 m, 2.00 m")


class _Pairs:
    def __init__(self, n, frames):
        self.n, self.n_frames = n, frames

    def __len__(self):
        return self.n


def test_every_run_of_every_split_goes_through_its_estimators_with_its_own_module(monkeypatch):
    from thesislib.traffic.close_calls.pipeline import GapHomography

    calls = []

    def noisy(sequences, estimators, model, homography, k_noise, draws, seed, run, tag):
        assert homography.offset_m == 2.5  # the calibrated estimator, the same for every run and split
        calls.append((len(sequences), tuple(estimators), model, k_noise, draws, seed, run, tag))
        return {est: f"{est} of run {run}, tag {tag}" for est in estimators}

    monkeypatch.setattr(experiment, "noisy_series", noisy)
    splits = _splits({"train": [[]], "validation": [[], []], "test": [[], [], []]})
    homography = GapHomography(np.eye(3), 2.5)
    series = experiment.split_series(splits, ["module 0", "module 1"], homography, PARAMS)
    assert set(series) == {"validation", "test"}  # the train split only trains the modules
    assert series["test"]["oracle"] == ["oracle of run 0, tag 4", "oracle of run 1, tag 4"]
    assert series["validation"]["pixel_gap"][1] == "pixel_gap of run 1, tag 10"
    assert series["validation"]["distance_module"] == ["distance_module of run 0, tag 10",
                                                       "distance_module of run 1, tag 10"]
    # test first, then validation; each run with its own module and the notebook's noise
    assert [(c[0], c[2], c[6], c[7]) for c in calls] == [(3, "module 0", 0, 4), (3, "module 1", 1, 4),
                                                        (2, "module 0", 0, 10), (2, "module 1", 1, 10)]
    assert all(c[1] == ESTIMATORS for c in calls) and calls[0][3:6] == (0.1, 2, 2)


def test_the_data_table_counts_each_split_and_its_kinds_of_close_call():
    splits = _splits({"train": [["crossing"], []], "validation": [["merging", "merging"]],
                      "test": [["crossing", "same approach"]]})
    assert report.data_metrics(splits) == {"train": {"sequences": 2, "true_events": 1, "hours": 0.02},
                                           "validation": {"sequences": 1, "true_events": 2, "hours": 0.01},
                                           "test": {"sequences": 1, "true_events": 2, "hours": 0.01}}
    train, validation, _ = report.data_rows(splits)
    assert train == ["train", 2, 6, "2.0", 1, "50", "1 crossing, 0 same approach, 0 merging"]
    assert validation[4:] == [2, "200", "0 crossing, 0 same approach, 2 merging"]


def test_too_few_true_close_calls_are_said_but_at_smoke():
    few = {"test": {"true_events": 12}}
    assert "only 12 true close calls" in report.too_few_true_events(few, "book")
    assert report.too_few_true_events(few, "smoke") is None
    assert report.too_few_true_events({"test": {"true_events": 100}}, "full") is None
    thin = {"test": {"true_events": 100}, "validation": {"true_events": 21}}
    assert "only 21 true close calls in the validation sequences" in report.too_few_true_events(thin, "book")
    assert report.too_few_true_events({**thin, "validation": {"true_events": 50}}, "book") is None


def test_the_plan_extent_is_the_crossing_and_the_grid_steps_finely_below_a_quarter_second():
    from thesislib.traffic.sim.scene import INTERSECTION

    x0, x1, y0, y1 = report.plan_extent()
    assert (x0 + x1) / 2 == pytest.approx(INTERSECTION[0]) and x1 - x0 == y1 - y0 == 60.0
    assert list(report.TTC_GRID[:5]) == [0.1, 0.15, 0.2, 0.25, 0.5] and report.TTC_GRID[-1] == 4.0


def test_the_thresholds_are_chosen_on_validation_and_the_test_counted_at_them(monkeypatch):
    # counts by split and threshold: on validation every estimator's F1 peaks at 1.0 s (the pixel gap's at
    # the grid's end, 2.0 s); the test counts at the chosen threshold are returned
    def counts(per_run, truths, sequences, ttc_s):
        name, est = per_run
        if name == "test":
            return np.array([[[ttc_s, 0, 0]]])
        best = 2.0 if est == "pixel_gap" else 1.0
        return np.array([[[3, 0, 0]]]) if ttc_s == best else np.array([[[1, 2, 2]]])

    monkeypatch.setattr(report, "run_counts", counts)
    series = {name: {est: (name, est) for est in ESTIMATORS} for name in ("validation", "test")}
    splits = _splits({"validation": [[]], "test": [[]]})
    thresholds, at_end, test_counts = report.thresholds_and_counts(series, splits, [0.5, 1.0, 2.0])
    assert thresholds == {"distance_module": 1.0, "homography": 1.0, "pixel_gap": 2.0, "oracle": 1.0}
    assert at_end == ["pixel_gap"] and test_counts["pixel_gap"][0, 0, 0] == 2.0
    assert report.split_counts(series, splits, "test", "oracle", 0.5)[0, 0, 0] == 0.5


def test_the_events_primary_comparison_is_at_95_and_the_two_others_one_family():
    rng = np.random.default_rng(0)
    counts = {est: rng.integers(0, 5, (3, 4, 3)) for est in ESTIMATORS}
    comparisons, family = report.event_comparisons(counts, {"smallest_effect": 0.05})
    assert list(comparisons) == ["module_vs_homography", "module_vs_pixel_gap", "oracle_vs_module"]
    assert family == pytest.approx(family_confidence(2))
    assert comparisons["module_vs_homography"].confidence == 0.95
    assert comparisons["oracle_vs_module"].confidence == pytest.approx(family)
    rows = report.comparison_rows(comparisons)
    assert [r[0] for r in rows] == ["module vs homography", "module vs pixel gap", "oracle vs module"]
    assert rows[0][1] == str(comparisons["module_vs_homography"])


def _candidates(labels, defined=None):
    labels = np.asarray(labels, bool)
    return {"scores": np.arange(len(labels), dtype=float), "labels": labels,
            "defined": np.ones(len(labels), bool) if defined is None else np.asarray(defined, bool)}


def test_the_onsets_are_nested_by_predictor_and_lead(monkeypatch):
    seen = []
    monkeypatch.setattr(report, "onset_candidates", lambda s, truth, vt, times, lead, features: (
        seen.append((s, lead, features)) or {"from": s, "lead": lead}))
    monkeypatch.setattr(report, "merge", lambda parts: parts[0])
    monkeypatch.setattr(report, "training_set", lambda train: ("x", len(train)))
    monkeypatch.setattr(report, "fit_logistic", lambda x, n: f"fitted on {n}")
    monkeypatch.setattr(report, "learned", lambda c, fitted: {**c, "learned": fitted})
    monkeypatch.setattr(report, "ttc_then_distance", lambda c: {**c, "tie_broken": True})
    draws = lambda name, est, r, i: [(f"{name}/{est}/{r}/{i}", None)]  # one draw per run and sequence
    series = {name: {est: [[draws(name, est, r, i) for i in range(2)] for r in range(2)] for est in ESTIMATORS}
              for name in ("validation", "test")}
    splits = {name: [(SimpleNamespace(times=None), None)] * 2 for name in ("validation", "test")}
    onsets = report.onset_sets(series, {"validation": [[], []], "test": [[], []]}, splits, 2, (0.5, 1.0))
    assert list(onsets) == list(report.PREDICTORS) and all(list(by) == [0.5, 1.0] for by in onsets.values())
    assert onsets["oracle"][1.0][1][0] == {"from": "test/oracle/1/0", "lead": 1.0}
    assert onsets["learned"][0.5][0][1] == {"from": "test/distance_module/0/1", "lead": 0.5, "learned": "fitted on 2"}
    assert onsets["ttc_then_distance"][1.0][1][1]["tie_broken"]
    # fitted on the validation sequences' estimates (a module that never trained on them)
    assert ("validation/distance_module/0/0", 0.5, True) in seen and ("test/homography/0/0", 0.5, False) in seen
    assert not any(s.startswith("train/") for s, _, _ in seen)


def test_the_anticipation_metrics_and_the_first_declared_scale_read_the_nested_onsets():
    perfect = _candidates([True, False, False, False])  # the highest score is the onset
    perfect["scores"] = perfect["scores"][::-1].copy()
    blind = _candidates([True, False, False, False], defined=[True, False, True, True])
    arm = lambda c: [[c, c], [c, c], [c, c]]  # 3 runs of 2 sequences
    onsets = {p: {lead: arm(perfect if p == "learned" else blind) for lead in (0.5, 1.0)} for p in report.PREDICTORS}
    out = report.anticipation_metrics(onsets, 3, 2, (0.5, 1.0))
    assert list(out) == ["anticipation", "anticipation_base_rate", "anticipation_no_ttc"]
    assert out["anticipation"]["learned"]["1"]["ap"] == pytest.approx(1.0)
    assert out["anticipation_base_rate"] == {"0.5": 0.25, "1": 0.25}
    assert out["anticipation_no_ttc"]["oracle"] == {"0.5": 0.25, "1": 0.25}
    first = report.first_declared(onsets)
    assert isinstance(first, Comparison) and first.effect == pytest.approx(1.0 - 0.25)
    assert first.smallest_effect == report.FIRST_DECLARED_EFFECT



def test_false_warnings_are_raised_at_negatives_when_a_warning_starts():
    from thesislib.traffic.close_calls.anticipation import false_warnings, merge

    # one pair over six frames: scores 5, 4, 1, 6, 6, 0; the onset is the candidate scoring 4
    c = {"scores": np.array([5.0, 4.0, 1.0, 6.0, 6.0, 0.0]), "labels": np.array([0, 1, 0, 0, 0, 0], bool),
         "previous": np.array([-1, 0, 1, 2, 3, 4])}
    # recall 1: threshold 4; on at frames 0, 1, 3, 4; raised at 0 (negative) and 3 (negative)
    assert false_warnings(c, recall=1.0) == (2, 4.0)
    # the same frames with frame 3 no longer following frame 2 (a gap): no change, it was raised anyway
    gap = {**c, "previous": np.array([-1, 0, 1, -1, 3, 4])}
    assert false_warnings(gap, recall=1.0) == (2, 4.0)
    # frame 4 cut from frame 3: raised again there
    cut = {**c, "previous": np.array([-1, 0, 1, 2, -1, 4])}
    assert false_warnings(cut, recall=1.0) == (3, 4.0)
    # merged sets keep each one's previous within itself
    both = merge([c, cut])
    assert list(both["previous"]) == [-1, 0, 1, 2, 3, 4, -1, 6, 7, 8, -1, 10]
    assert false_warnings(both, recall=1.0) == (5, 4.0)
    assert false_warnings({**c, "labels": np.zeros(6, bool)}) == (0, pytest.approx(float("nan"), nan_ok=True))
    with pytest.raises(ValueError, match="recall"):
        false_warnings(c, recall=0.0)


def test_the_warning_scores_count_per_hour_with_an_interval():
    c = {"scores": np.array([5.0, 4.0, 1.0, 6.0]), "labels": np.array([0, 1, 0, 0], bool),
         "previous": np.array([-1, 0, 1, 2])}
    onsets = {p: {1.0: [[c, c, c], [c, c, c]]} for p in report.PREDICTORS}
    out = report.warning_scores(onsets, 2, 3, hours_per_item=0.5, recall=1.0)
    # every sequence: 2 false warnings (frames 0 and 3) in half an hour
    assert out["learned"]["per_hour"] == pytest.approx(4.0) and out["learned"]["recall"] == 1.0
    assert report.warning_rows(out)[0][0] == "learned"



def test_false_warnings_per_hour_equals_merging_each_subset():
    from thesislib.traffic.close_calls.anticipation import false_warnings, false_warnings_per_hour, merge

    rng = np.random.default_rng(3)

    def sequence(n):  # pairs of random length, each a chain of consecutive frames; ties in the scores
        previous, k = [], 0
        while k < n:
            length = min(int(rng.integers(1, 8)), n - k)
            previous += [-1] + list(range(k, k + length - 1))
            k += length
        return {"scores": rng.integers(0, 12, n).astype(float), "labels": rng.random(n) < 0.15,
                "previous": np.array(previous)}

    candidates = [[sequence(int(rng.integers(20, 60))) for _ in range(5)] for _ in range(2)]
    statistic = false_warnings_per_hour(candidates, hours_per_item=0.25, recall=0.5)
    for runs, items in (([0, 1], [0, 1, 2, 3, 4]), ([1], [0, 3]), ([0], [2])):
        direct = np.mean([false_warnings(merge([candidates[r][i] for i in items]), 0.5)[0] / (0.25 * len(items))
                          for r in runs])
        assert statistic(runs, items) == pytest.approx(direct)

def test_the_primary_anticipation_comparison_is_against_the_tie_breaking_control():
    perfect = _candidates([True, False, False, False])
    perfect["scores"] = perfect["scores"][::-1].copy()
    blind = _candidates([True, False, False, False])
    onsets = {p: {lead: [[perfect if p == "learned" else blind] * 2] * 3 for lead in (0.5, 1.0)}
              for p in report.PREDICTORS}
    ahead, family = report.ahead_comparisons(onsets, {"smallest_effect": 0.2}, (0.5, 1.0))
    assert report.PRIMARY_AHEAD == "learned_vs_ttc_then_distance_1" and ahead[report.PRIMARY_AHEAD].confidence == 0.95
    assert report.REVISED_AHEAD in ahead and ahead[report.REVISED_AHEAD].confidence == family
    assert "learned_vs_ttc_then_distance_0.5" in ahead and "learned_vs_distance_module_0.5" not in ahead

def test_the_figures_draw_what_they_are_given():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from thesislib.traffic import intersection_camera

    path = SimpleNamespace(points=np.array([[0.0, 0.0], [10.0, 10.0]]))
    splits = _splits({"test": [["crossing"], ["merging"]]})
    splits.sequences["test"][0][0].paths = [path, path]
    fig = figures.plan(splits, intersection_camera(), 1.5)
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 3  # two paths, the camera; and the colour bar
    grids = {name: np.zeros((4, 4)) for name in ("truth", "exposure", *report.LOCATED)}
    fig = figures.maps(grids)
    assert [ax.get_title() for ax in fig.axes] == ["truth", "exposure", "distance module", "homography", "oracle"]
    onsets = {p: {1.0: [[_candidates([True, False, True])]]} for p in report.PREDICTORS}
    onsets["pixel_gap"][1.0] = [[_candidates([False, False])]]  # no onset: no curve
    fig = figures.roc(onsets)
    drawn = {line.get_label(): line for line in fig.axes[0].lines if not line.get_label().startswith("_")}
    assert set(drawn) == {"learned", "ttc then distance", "distance module", "homography", "oracle"}
    assert drawn["learned"].get_linestyle() == "--" and drawn["oracle"].get_color() == figures.COLOURS["oracle"]
    plt.close("all")
