"""Notebook 09's steps (``thesislib.binpicking.picking.episodes``: reading notebook 03's models, the
calibration, the episodes played), what it reports of them (``report``) and its figure
(``figures``), on hand-made jobs and episodes: notebook 03's jobs and the simulator are stood in for."""

from types import SimpleNamespace

import numpy as np
import pytest

import thesislib.jobs
from thesislib.binpicking import pipeline
from thesislib.binpicking.picking import episodes, figures, report
from thesislib.binpicking.picking.policies import POLICIES
from thesislib.binpicking.picking.simulation import Episode, PickingConfig
from thesislib.jobs import Job, probe
from thesislib.style import PALETTE

UPSTREAM = {"families": "bin,table", "n_scenes": 40, "n_test": 10, "n_val": 5, "seed": 3, "image_size": 96,
            "iterations": 50, "detector_iterations": 60, "runs": 3, "width": 8}


def _episode(policy, seed, success=True, removed=(1,), hidden=0, stopped=False, missed=0):
    return Episode(policy=policy, family="bin", seed=seed, target=0, success=success, removed=list(removed),
                   unnecessary=len(removed) - 1, failed_picks=0, disturbance_m=0.01 * seed, target_rise_m=0.02,
                   max_moved_m=0.0, target_missed=missed, hidden=hidden, stopped_at_max_picks=stopped)


def test_the_upstream_metrics_are_notebook_03s_parameters_the_picking_depends_on():
    assert episodes.upstream_metrics(UPSTREAM) == {"n_scenes": 40, "n_test": 10, "image_size": 96, "iterations": 50,
                                                   "detector_iterations": 60, "runs": 3}


@pytest.fixture
def notebook_03(monkeypatch, tmp_path):
    """Notebook 03's detector and main runs stood in for: the relationship run ``(bin, gn, 0)`` is done
    before the notebook reads; each run's scores name it."""
    monkeypatch.setattr(pipeline, "detector_job", probe)
    monkeypatch.setattr(pipeline, "detector_spec", lambda upstream, channels, data: {"x": channels})

    def main_runs(upstream, folder, runs):
        return {(f, kind, k): Job(probe, {"x": k, "family": f, "settings": {"kind": kind}})
                for f in upstream["families"].split(",") for kind in ("gn", "baseline") for k in range(runs)}

    monkeypatch.setattr(pipeline, "main_runs", main_runs)
    done = set()

    def run(jobs, root, executor, device):
        outputs = [{"info": {"key": "detector", "cached": False, "score_threshold": 0.4, "ap50": 0.8}}
                   if job.spec == {"x": 3} else {"job": job.spec} for job in jobs]
        done.update(str(job.folder(root)) for job in jobs)
        return outputs

    monkeypatch.setattr(thesislib.jobs, "run", run)
    monkeypatch.setattr(thesislib.jobs, "complete", lambda folder: str(folder) in done)

    def scores(out):
        spec = out["job"]
        gn = 0.01 if spec["settings"]["kind"] == "gn" else 0
        f1 = {"bin": 0.5, "table": 0.6}[spec["family"]] + 0.1 * spec["x"] + gn
        return {"pred": {"test_f1": f1, "threshold": 0.35}, "gt": {"test_f1": f1 + 0.2, "threshold": 0.5}}

    monkeypatch.setattr(episodes, "run_scores", scores)
    nb = SimpleNamespace(data=tmp_path, jobs=tmp_path / "jobs", executor=None, device="cpu")
    done.add(str(main_runs(UPSTREAM, None, 1)[("bin", "gn", 0)].folder(nb.jobs)))
    return nb


def test_notebook_03s_models_come_nested_by_family_and_kind_the_gns_first(notebook_03):
    models = episodes.read_models(UPSTREAM, notebook_03, 2)
    assert list(models.models) == ["bin", "table"] and list(models.models["bin"]) == ["gn", "baseline"]
    bin_gn = models.models["bin"]["gn"]
    assert [m["cached"] for m in bin_gn] == [True, False]  # known before the runs ran
    assert bin_gn[1] == {"test_f1_pred_boxes": pytest.approx(0.61), "test_f1_gt_boxes": pytest.approx(0.81),
                         "edge_threshold": 0.35, "cached": False, "key": models.runs[("bin", "gn", 1)].key()}
    assert models.models["table"]["baseline"][0]["test_f1_pred_boxes"] == pytest.approx(0.6)
    assert models.detector_metrics() == {"key": "detector", "cached": False, "score_threshold": 0.4}
    assert len(models.runs) == len(models.scores) == 8 and models.seconds >= 0
    rows = report.model_rows(models.models)
    assert [r[:3] for r in rows] == [["bin", "GN", 0], ["bin", "GN", 1], ["table", "GN", 0], ["table", "GN", 1],
                                     ["bin", "baseline", 0], ["bin", "baseline", 1], ["table", "baseline", 0],
                                     ["table", "baseline", 1]]
    assert rows[0][3:] == ["read from notebook 03's job", "0.510", "0.35"] and rows[1][3] == "trained here"


def test_the_calibration_plans_on_validation_scenes_and_the_episodes_on_test_scenes(notebook_03, monkeypatch):
    from thesislib.binpicking.relations.training import THRESHOLDS

    models = episodes.read_models(UPSTREAM, notebook_03, 1)
    asked = {}

    def jobs(upstream, detector, runs, scenes, policies, picking, device, root, **kw):
        asked.setdefault("jobs", []).append((scenes, list(policies), device, kw))
        return [Job(probe, {"x": scenes})]

    monkeypatch.setattr(episodes, "episode_jobs", jobs)
    monkeypatch.setattr(episodes, "match_removals", lambda outputs, scores, grid, runs: (
        {"bin": {"baseline": [0.45]}}, {"bin": {"episodes": len(outputs), "scores": len(scores), "grid": len(grid)}}))
    params = {"calibration_scenes": 4, "n_scenes": 2, "policies": "oracle,gn", "device": "auto", "model_runs": 1,
              "targets_per_scene": 2}
    matched, summary, seconds = episodes.calibrate(UPSTREAM, models, params, PickingConfig(), notebook_03)
    assert matched == {"bin": {"baseline": [0.45]}} and summary == {"bin": {"episodes": 1, "scores": 4,
                                                                            "grid": len(THRESHOLDS)}}
    assert asked["jobs"][0][:3] == (4, [], "auto") and asked["jobs"][0][3]["split"] == "val"
    outputs = [{"scenes": [{"seed": 1}, None], "episodes": [[["oracle", 0, _episode("oracle", 1, hidden=2).as_dict()],
                                                             ["gn", 0, _episode("gn", 1).as_dict()]], []]}]
    monkeypatch.setattr(thesislib.jobs, "run", lambda jobs, root, executor, device: outputs)
    played = episodes.play(UPSTREAM, models, params, PickingConfig(), matched, notebook_03)
    assert asked["jobs"][0][3]["targets_per_scene"] == 2
    assert asked["jobs"][1][:2] == (2, ["oracle", "gn"]) and asked["jobs"][1][3] == {"matched": matched,
                                                                                    "targets_per_scene": 2}
    assert played.info == [{"seed": 1}] and played.skipped == 1 and list(played.runs_of) == ["oracle", "gn"]
    assert played.clusters.tolist() == [0]  # one scene, the first
    assert played.outcomes("gn", "removed").tolist() == [[1.0]]
    assert played.summary().startswith("1 episodes per policy and model run (1 scene(s) without an obstructed object "
                                       "skipped)")
    assert played.summary().endswith(f"{played.seconds:.0f} s for 2 policies; 1 episode(s) hold objects too hidden "
                                     "to be seen (2 in all)")


def test_the_policies_metrics_are_the_episodes_means_and_intervals():
    runs_of = {"oracle": [[_episode("oracle", 1), _episode("oracle", 2, success=False, removed=(1, 2))]],
               "gn": [[_episode("gn", 1, missed=1), _episode("gn", 2, stopped=True)],
                      [_episode("gn", 1, success=False), _episode("gn", 2)]]}
    out = report.policy_metrics(runs_of, ["oracle", "gn"])
    assert list(out) == ["budget_shortfall", "outcomes", "policies"] and out["budget_shortfall"] == {}
    assert out["outcomes"]["oracle"]["removed"] == [[1.0, 2.0]] and out["outcomes"]["gn"]["success"] == [[1, 1], [0, 1]]
    assert list(out["outcomes"]["gn"]) == ["success", "removed", "unnecessary", "disturbance_m", "failed_picks",
                                           "target_missed", "stopped_at_max_picks"]
    gn = out["policies"]["gn"]
    assert gn["success"] == 0.75 and gn["runs"] == 2 and gn["episodes"] == 2
    assert gn["target_missed"] == 0.25 and gn["stopped_at_max_picks"] == 1
    assert gn["success_interval"]["value"] == 0.75 and set(gn) >= {f"{k}_interval" for k in report.INTERVALS}
    assert report.stopped_at_max_picks(out["policies"]) == {"gn": 1}


def test_the_matching_table_gives_each_runs_threshold_and_removals():
    matching = {"bin": {"episodes": 12, "gn_threshold": [0.5, 0.45], "gn_removals": [1.25, 1.0],
                        "baseline_threshold": [0.6, 0.6], "baseline_removals": [0.5, 0.75],
                        "matched_threshold": [0.4, 0.35], "matched_removals": [1.2, 1.0]}}
    assert report.matching_rows(matching) == [["bin", 12, "0.5: 1.25, 0.45: 1.00", "0.6: 0.50, 0.6: 0.75",
                                               "0.4: 1.20, 0.35: 1.00"]]


def test_the_figure_draws_every_policy_in_the_palette():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    assert figures.POLICY_COLOURS["direct"] == PALETTE["no_action"] and figures.POLICY_COLOURS["gn"] == PALETTE["ours"]
    assert [figures.marker(p) for p in ("gn_closed", "baseline_matched", "gn_budget", "oracle")] == ["s", "D", "^", "o"]
    assert set(figures.POLICY_COLOURS) >= set(POLICIES)  # every policy has its colour
    assert figures.hatch("baseline_closed") == "//" and figures.hatch("gn") is None
    assert figures.success_bounds({"value": 0.9, "low": 0.7, "high": 1.2}) == (0.7, 1)
    assert figures.success_bounds({"value": 0.5, "low": -np.inf, "high": np.inf}) == (0.5, 0.5)
    scores = {p: {"success_interval": {"value": 0.5, "low": 0.2, "high": 0.8}, "removed": 1.0, "disturbance_m": 0.02}
              for p in ("oracle", "gn_closed", "direct")}
    fig = figures.policies(scores)
    success, disturbance = fig.axes
    assert [t.get_text() for t in success.get_legend().get_texts()] == [
        "oracle (ground-truth graph)", "GN, closed-loop", "lift at once"]
    assert len(disturbance.patches) == 3 and disturbance.patches[1].get_hatch() == "//"
    plt.close("all")
