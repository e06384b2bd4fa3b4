"""The number of workers never changes a result: for every notebook that declares ``workers``, its
parallel parts run at tiny sizes with ``workers`` 1 and 2, in separate temporary folders, give the
same outputs, bit for bit for arrays (notebook 05's time-budgeted numbers aside: its runs are
compared epoch by epoch; the bin scenes' depth, whose renderer varies in its last bits between calls,
to a hundredth of a millimetre). The machine's default of ``workers`` itself: ``tests/test_workers_default.py``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from thesislib import jobs
from thesislib.parallel import run_jobs


def _arrays(root: Path) -> dict[str, dict[str, np.ndarray]]:
    """Every ``.npz`` under ``root`` (its path from there: the folders are named by their keys,
    the same in both roots), its arrays by name."""
    out = {}
    for path in sorted(root.rglob("*.npz")):
        with np.load(path, allow_pickle=False) as data:
            out[path.relative_to(root).as_posix()] = {k: data[k] for k in data.files}
    return out


def _bits(array: np.ndarray) -> tuple:
    """What makes two arrays the same bit for bit (NaN included, which ``==`` never matches)."""
    return array.dtype.str, array.shape, np.ascontiguousarray(array).tobytes()


def _same_arrays(a: dict, b: dict, close: dict[str, float] | None = None) -> None:
    """Every array bit for bit, except those named in ``close``: the same dtype, shape and
    infinities, and values within the given absolute tolerance."""
    assert a.keys() == b.keys() and a
    for name in a:
        assert a[name].keys() == b[name].keys(), name
        for key in a[name]:
            x, y = a[name][key], b[name][key]
            if key in (close or {}):
                assert x.dtype == y.dtype and x.shape == y.shape, (name, key)
                assert np.array_equal(np.isinf(x), np.isinf(y)), (name, key)
                finite = np.isfinite(x)
                assert np.abs(x[finite] - y[finite]).max(initial=0.0) <= close[key], (name, key)
            else:
                assert _bits(x) == _bits(y), (name, key)


def _untimed(value):
    """``value`` (JSON) without its timings, which no two runs share."""
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if not any(t in k for t in ("second", "time"))}
    return [_untimed(v) for v in value] if isinstance(value, list) else value


def _same_outputs(a: list[dict], b: list[dict]) -> None:
    """Two lists of job outputs (:func:`thesislib.jobs.read_output`): equal values (timings
    aside), arrays bit for bit, state dicts tensor for tensor."""
    import torch

    assert len(a) == len(b) and a
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for key in x:
            if isinstance(x[key], np.ndarray):
                assert _bits(x[key]) == _bits(y[key]), key
            elif isinstance(x[key], dict) and x[key] and all(torch.is_tensor(v) for v in x[key].values()):
                assert all(torch.equal(x[key][n], y[key][n]) for n in x[key]), key
            else:
                same = json.dumps(_untimed(x[key]), sort_keys=True) == json.dumps(_untimed(y[key]), sort_keys=True)
                assert same or any(t in key for t in ("second", "time")), key


def test_02_bin_scenes_simulates_the_same_scenes_with_one_or_two_workers(tmp_path):
    from thesislib.binpicking import SceneConfig, generate_dataset

    small = SceneConfig(family="bin", image_size=64, min_objects=2, max_objects=4, settle_steps=120)
    for workers in (1, 2):
        generate_dataset(tmp_path / f"w{workers}", n_scenes=16, seed=3, config=small, workers=workers, progress=False)
    one, two = _arrays(tmp_path / "w1"), _arrays(tmp_path / "w2")
    assert len(one) == 2  # two shards: the two workers made one each
    # PyBullet's TinyRenderer returns a depth buffer whose last bits can change from one call to the
    # next in the same process, whatever the workers (measured: 1 of 8 repeated generations of these
    # 16 scenes, in one process, differed in depth alone, by at most 1.8e-6 m; the images, masks and
    # labels never did), so depth is compared to a micrometre and everything else bit for bit.
    _same_arrays(one, two, close={"depth": 1e-5})


def test_03_relationship_models_trains_the_same_runs_with_one_or_two_workers(tmp_path):
    """Notebook 03's runs go through thesislib.jobs' local executor (its scenes through 02's
    simulator, tested above): two relationship runs, in one process or side by side."""
    from test_pipeline import _detector_output, _job

    folder, _ = _detector_output(tmp_path)
    planned = [_job(folder, seed=0), _job(folder, seed=1, kind="baseline")]
    one = jobs.run(planned, tmp_path / "w1", jobs.Executor("local", workers=1))
    two = jobs.run(planned, tmp_path / "w2", jobs.Executor("local", workers=2))
    _same_outputs(one, two)


def test_05_spherical_disks_trains_the_same_runs_epoch_by_epoch_with_one_or_two_workers(tmp_path):
    """Notebook 05's runs (thesislib.jobs, local executor) with a budget shorter than an epoch: each
    trains its one required epoch, whose errors are the same; its seconds are not compared."""
    from thesislib.spherical.rpn import planned_runs

    params = {"seed": 0, "reading": "diameter", "n_train": 8, "n_val": 4, "n_test": 4, "budget_s": 0.001,
              "epochs": 1, "device": "cpu", "runs": 1}
    planned = planned_runs(params, [1])
    assert len(planned) >= 2
    one = jobs.run(planned, tmp_path / "w1", jobs.Executor("local", workers=1))
    two = jobs.run(planned, tmp_path / "w2", jobs.Executor("local", workers=2))
    for x, y in zip(one, two, strict=True):
        at = [i for i, e in enumerate(x["epoch"]) if e <= params["epochs"]]  # the equal-epochs evaluations
        assert at and [y["epoch"][i] for i in at] == [x["epoch"][i] for i in at]
        for key in ("val_errors", "test_errors"):
            assert np.array_equal(x[key][at], y[key][at]), key
        assert [x["val_ape"][i] for i in at] == [y["val_ape"][i] for i in at]


def _frames(tmp_path, **poses):
    from thesislib.traffic.sim.frames import generate_dataset

    for workers in (1, 2):
        generate_dataset(tmp_path / f"w{workers}", n_frames=16, seed=2, workers=workers, progress=False, **poses)
    return _arrays(tmp_path / "w1"), _arrays(tmp_path / "w2")


def test_06_vehicle_distances_simulates_the_same_frames_with_one_or_two_workers(tmp_path):
    one, two = _frames(tmp_path)
    assert len(one) >= 2
    _same_arrays(one, two)


def test_07_spherical_distances_simulates_the_same_posed_frames_with_one_or_two_workers(tmp_path):
    from thesislib.traffic.sim.poses import PoseRanges

    one, two = _frames(tmp_path, poses=(PoseRanges(), "unseen"))
    assert len(one) >= 2
    _same_arrays(one, two)


def test_08_close_calls_simulates_the_same_sequences_and_close_calls_with_one_or_two_workers(tmp_path):
    from thesislib.traffic import intersection_camera
    from thesislib.traffic.close_calls import experiment

    params = {"seed": 1, "seconds": 8.0, "ttc_s": 1.5, "flow_per_lane_h": 900.0, "risky_rate": 0.3,
              "n_train_sequences": 2, "n_val_sequences": 1, "n_test_sequences": 2}
    camera = intersection_camera()
    one = experiment.simulate_splits({**params, "workers": 1}, camera, tmp_path / "w1")
    two = experiment.simulate_splits({**params, "workers": 2}, camera, tmp_path / "w2")
    assert json.dumps(one.truths, sort_keys=True, default=str) == json.dumps(two.truths, sort_keys=True, default=str)
    assert one.hours == two.hours
    _same_arrays(_arrays(tmp_path / "w1"), _arrays(tmp_path / "w2"))
    # the sequences' other shards (not .npz), byte for byte
    files = lambda root: {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
                          if p.is_file() and p.suffix not in (".npz", ".lock") and "lock" not in p.name
                          and p.name != "manifest.json"}
    assert files(tmp_path / "w1") == files(tmp_path / "w2")


def picking_job(spec: dict) -> dict:
    """Notebook 09's episodes, in small: the policies that need no trained model, played on scene
    ``spec["seed"]`` of a small table (the job's of notebook 09 add the learned ones)."""
    from thesislib.binpicking.picking.simulation import PickingConfig, PickingScene, choose_target, run_episode
    from thesislib.binpicking.sim.scenes import SceneConfig

    scene = PickingScene.make(spec["seed"], SceneConfig(family="table", image_size=64), n_objects=4)
    target = choose_target(scene, np.random.default_rng(spec["seed"]))
    if target is None:
        return {"episodes": []}
    config = PickingConfig(settle_steps=60, max_picks=6)
    return {"episodes": [run_episode(scene, target, policy, config).as_dict()
                         for policy in ("oracle", "depth", "random", "direct")]}


def test_09_picking_order_plays_the_same_episodes_with_one_or_two_workers(tmp_path):
    """Notebook 09's episode jobs go through the local executor's pool (thesislib.parallel.run_jobs;
    a job's function must be a thesislib module's, so this one is called through the pool directly)."""
    from functools import partial

    planned = [partial(picking_job, {"seed": seed}) for seed in (0, 1)]
    one, two = run_jobs(planned, 1), run_jobs(planned, 2)
    assert json.dumps(one) == json.dumps(two)
    assert any(out["episodes"] for out in one)


def test_run_jobs_returns_the_same_in_order_with_one_or_two_workers():
    """The forked pool every local executor uses: results in the jobs' order, each on one thread."""
    import torch

    jobs_ = [lambda k=k: (k, torch.get_num_threads(), float(torch.randn(3, generator=torch.Generator().manual_seed(k)).sum()))
             for k in range(5)]
    assert run_jobs(jobs_, 1) == run_jobs(jobs_, 2)
