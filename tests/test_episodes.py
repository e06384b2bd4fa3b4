"""Notebook 09's episodes as jobs (``thesislib.binpicking.picking.episodes``): the jobs cover each family's
picking scenes once, in order, with the family's own model runs, and their episodes come back in
scene order, a list per model run."""

from thesislib.binpicking.picking.episodes import episode_jobs, gather
from thesislib.binpicking.picking.simulation import Episode, PickingConfig
from thesislib.jobs import Job, probe


def _episode(policy, seed):
    return Episode(policy=policy, family="bin", seed=seed, target=0, success=True, removed=[1], unnecessary=0,
                   failed_picks=0, disturbance_m=0.0, target_rise_m=0.02, max_moved_m=0.0).as_dict()


def test_the_jobs_cover_every_scene_once_with_the_familys_own_runs(tmp_path):
    upstream = {"families": "bin,table", "n_scenes": 40, "n_test": 10, "seed": 3}
    runs = {(f, kind, k): Job(probe, {"x": k, "family": f, "settings": {"kind": kind}}) for f in ("bin", "table")
            for kind in ("gn", "baseline") for k in range(2)}
    detector = Job(probe, {"x": 99})
    planned = episode_jobs(upstream, detector, runs, 8, ["oracle", "gn"], PickingConfig(), "cpu", tmp_path,
                           scenes_per_job=3)
    scenes = [tuple(s) for job in planned for s in job.spec["scenes"]]
    assert scenes == [(f, i) for f in ("bin", "table") for i in range(30, 38)]
    assert len(planned) == 2 * 3 and all(len(job.spec["scenes"]) <= 3 for job in planned)
    table = planned[-1].spec["runs"]["gn"]
    assert [settings for _, settings in table] == [{"kind": "gn"}] * 2
    assert [folder for folder, _ in table] == [str(runs[("table", "gn", k)].folder(tmp_path)) for k in range(2)]


def test_gather_puts_the_episodes_back_in_scene_order_per_run():
    outputs = [{"scenes": [{"seed": 1}, None],
                "episodes": [[["oracle", 0, _episode("oracle", 1)], ["gn", 0, _episode("gn", 1)],
                              ["gn", 1, _episode("gn", 1)]], []]},
               {"scenes": [{"seed": 2}], "episodes": [[["oracle", 0, _episode("oracle", 2)],
                                                       ["gn", 0, _episode("gn", 2)], ["gn", 1, _episode("gn", 2)]]]}]
    runs_of, info, skipped = gather(outputs, ["oracle", "gn"], 2)
    assert skipped == 1 and [s["seed"] for s in info] == [1, 2]
    assert len(runs_of["oracle"]) == 1 and len(runs_of["gn"]) == 2
    assert [[e.seed for e in run] for run in runs_of["gn"]] == [[1, 2], [1, 2]]


def test_the_baselines_threshold_is_matched_to_the_gns_removals_run_by_run():
    from thesislib.binpicking.picking.episodes import match_removals

    grid = [0.25, 0.5, 0.75]
    # two jobs of family bin (two scenes each), one run per model: the GN at its own 0.5 plans 2 and 1 removals
    outputs = [{"family": "bin", "removals": {"gn": [[[3, 2, 0]]], "baseline": [[[4, 1, 0]]]}},
               {"family": "bin", "removals": {"gn": [[[2, 1, 1]]], "baseline": [[[2, 0, 0]]]}}]
    scores = {("bin", "gn", 0): {"pred": {"threshold": 0.5}}, ("bin", "baseline", 0): {"pred": {"threshold": 0.75}}}
    matched, summary = match_removals(outputs, scores, grid, 1)
    # the GN's mean at 0.5 is 1.5; the baseline's means are 3, 0.5 and 0: 0.5 is the nearest (by 1)
    assert summary["bin"]["episodes"] == 2 and summary["bin"]["gn_removals"] == [1.5]
    assert matched == {"bin": {"baseline": [0.5]}} and summary["bin"]["matched_removals"] == [0.5]
    assert summary["bin"]["baseline_removals"] == [0.0] and summary["bin"]["baseline_threshold"] == [0.75]
