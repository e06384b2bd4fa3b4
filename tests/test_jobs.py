"""The job interface (thesislib.jobs): keys, whole-or-nothing folders, executors, reruns after a kill."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from thesislib import jobs
from thesislib.jobs import Executor, Job, complete, probe, read_output, run, write_output


def test_a_job_is_a_module_level_function_of_json_values():
    assert Job(probe, {"x": 2}).key() == Job(probe, {"x": 2}).key() != Job(probe, {"x": 3}).key()
    with pytest.raises(ValueError, match="top level of its module"):
        Job(lambda spec: {}, {})
    with pytest.raises(ValueError, match="JSON values only"):
        Job(probe, {"x": object()})
    folder = Job(probe, {"x": 2}).folder("/r")
    assert folder.parent.as_posix() == "/r" and folder.name.startswith("probe-")


def test_outputs_come_back_as_written_and_a_half_written_folder_is_not_complete(tmp_path):
    state = torch.nn.Linear(3, 2).state_dict()
    folder = write_output(tmp_path / "one", {"weights": state, "curve": np.arange(4.0), "best": 3, "name": "gn"},
                          {"key": "k"})
    back = read_output(folder)
    assert back["best"] == 3 and back["name"] == "gn" and np.array_equal(back["curve"], np.arange(4.0))
    assert all(torch.equal(back["weights"][k], state[k]) for k in state)
    assert not list(tmp_path.glob(".one.*"))  # no temporary folder left
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "values.json").write_text(json.dumps({"best": 1}))
    assert not complete(tmp_path / "half")
    with pytest.raises(FileNotFoundError, match="no complete job output"):
        read_output(tmp_path / "half")


def test_large_arrays_come_back_memory_mapped_and_equal(tmp_path, monkeypatch):
    monkeypatch.setattr(jobs, "LARGE_BYTES", 100)
    big, small = np.arange(64, dtype=np.float16).reshape(4, 16), np.arange(3)
    folder = write_output(tmp_path / "maps", {"big": big, "small": small}, {})
    assert (folder / "big.npy").is_file() and not (folder / "small.npy").exists()
    back = read_output(folder)
    assert isinstance(back["big"], np.memmap) and back["big"].dtype == np.float16
    assert np.array_equal(back["big"], big) and np.array_equal(back["small"], small)
    back["big"][0, 0] = 7  # copy-on-write: the reader may write, the folder stays as it was
    assert read_output(folder)["big"][0, 0] == 0


def test_executors_are_checked_before_any_work(monkeypatch):
    with pytest.raises(ValueError, match="executor must be one of"):
        Executor("cluster")
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(ValueError, match="executor 'slurm' needs SLURM's sbatch"):
        Executor("slurm")
    with pytest.raises(ValueError, match="workers"):
        Executor("local", workers=0)


@pytest.mark.parametrize("executor", ["local", "submitit-debug", "submitit-local"])  # whole notebooks: make test-cluster
def test_every_executor_gives_the_same_results_read_from_the_folders(tmp_path, executor):
    todo = [Job(probe, {"x": x}) for x in (1, 2, 3)]
    out = run(todo, tmp_path / "jobs", Executor(executor, workers=2, executor_folder=str(tmp_path / "logs")))
    assert [o["square"] for o in out] == [1.0, 4.0, 9.0] and np.array_equal(out[2]["values"], [0.0, 3.0, 6.0])
    assert all(o["threads"] == 1 for o in out)  # one thread each, off a cluster
    assert all(complete(job.folder(tmp_path / "jobs")) for job in todo)


def test_a_rerun_after_a_killed_job_redoes_that_job_only(tmp_path):
    root = tmp_path / "jobs"
    todo = [Job(probe, {"x": 1}), Job(probe, {"x": 2, "die_once": str(tmp_path / "died")}), Job(probe, {"x": 3})]
    first = run(todo[:1], root)[0]
    with pytest.raises(Exception):  # the second job's own (forked) process dies midway
        run(todo, root, Executor("local", workers=2))
    assert not complete(todo[1].folder(root)) and not list(root.glob(".probe-*"))  # nothing half-written
    again = run(todo, root, Executor("local", workers=2))
    assert again[0]["pid"] == first["pid"]  # read back, not run again
    assert [o["square"] for o in again] == [1.0, 4.0, 9.0]


def test_every_notebook_takes_the_executor_options_and_refuses_what_it_cannot_run(monkeypatch):
    from thesislib.profiles import chapter

    scope = {"profile": "smoke", "seed": 0, "results_dir": "results", "device": "auto", "executor": "submitit-local"}
    assert chapter("08_close_calls").resolve_scope(scope)["executor"] == "submitit-local"
    with pytest.raises(ValueError, match="do not go through thesislib.jobs yet"):
        chapter("04_projection_invariance").resolve_scope(scope)
    assert chapter("04_projection_invariance").resolve_scope({**scope, "executor": "local"})["slurm_minutes"] == 120
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(ValueError, match="executor 'slurm' needs SLURM's sbatch"):
        chapter("08_close_calls").resolve_scope({**scope, "executor": "slurm"})
    with pytest.raises(ValueError, match="slurm_minutes"):
        chapter("08_close_calls").resolve_scope({**scope, "slurm_minutes": 0})
    params = chapter("08_close_calls").resolve_scope(scope)
    assert Executor.of(params).executor == "submitit-local" and Executor.of(params).workers == params["workers"]


def test_slurm_jobs_go_out_as_one_array_with_their_allocation(tmp_path, monkeypatch):
    """Up to submission, with a stand-in sbatch that keeps the script it is given (no cluster here): one
    array, all of it at once (the cluster's scheduler limits it, not `workers`)."""
    from thesislib.jobs import slurm_submit

    bin_dir, kept = tmp_path / "bin", tmp_path / "submitted"
    bin_dir.mkdir(), kept.mkdir()
    (bin_dir / "sbatch").write_text(f'#!/bin/sh\ncp "$1" {kept}/\necho "Submitted batch job 4242"\n')
    (bin_dir / "srun").write_text("#!/bin/sh\nexit 0\n")
    for tool in ("sbatch", "srun"):
        (bin_dir / tool).chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}:{__import__('os').environ['PATH']}")
    ex = Executor("slurm", workers=2, slurm_partition="gpu", slurm_gpus_per_job=1, slurm_cpus_per_job=6,
                  slurm_minutes=90)
    todo = [(Job(probe, {"x": x}), str(tmp_path / "jobs" / f"probe-{x}")) for x in (1, 2, 3)]
    handles = slurm_submit(todo, tmp_path / "logs", ex)
    assert len(handles) == 3 and all(str(h.job_id).startswith("4242") for h in handles)
    script = next(kept.iterdir()).read_text()
    for line in ("#SBATCH --array=0-2%3", "#SBATCH --partition=gpu", "#SBATCH --cpus-per-task=6",
                 "#SBATCH --gpus-per-node=1", "#SBATCH --time=90"):
        assert line in script, line


def test_a_jobs_key_covers_the_modules_its_functions_import_when_they_run():
    from thesislib.codehash import source_files

    def names(module, calls):
        return {p.relative_to(Path(jobs.__file__).parents[1]).as_posix() for p in source_files(module, calls=calls)}

    # notebook 08's module runs import the distance module's training inside the job function, and
    # the pairs' closest distances come from a module that VehiclePairs imports inside its __init__
    for helper in ("thesislib/traffic/distance/training.py", "thesislib/traffic/sim/separation.py"):
        assert helper in names("thesislib.traffic.close_calls.pipeline", True)
    assert "thesislib/traffic/sim/separation.py" not in names("thesislib.traffic.close_calls.pipeline", False)
    # notebook 03's jobs read the simulated scenes through a loader that imports the simulator when called
    assert "thesislib/binpicking/sim/scenes.py" in names("thesislib.binpicking.pipeline", True)


@pytest.mark.parametrize("executor", ["submitit-debug", "local"])
def test_a_failed_job_is_reported_after_the_others_finish(tmp_path, executor):
    """The jobs run in turn here: the second still runs after the first failed."""
    bad, good = Job(probe, {"x": 1, "fail": True}), Job(probe, {"x": 2})
    with pytest.raises(RuntimeError, match="1 of 2 job"):
        run([bad, good], tmp_path, Executor(executor))
    assert complete(good.folder(tmp_path)) and not complete(bad.folder(tmp_path))


def test_a_job_that_another_process_runs_is_waited_for_not_run_twice(tmp_path):
    """Two processes that start the same job at once, as notebook 09 beside notebook 03: one runs it,
    the other waits for it and then finds its output complete."""
    from multiprocessing import get_context

    runs = tmp_path / "runs"
    job = Job(probe, {"x": 5, "sleep": 1.0, "count": str(runs)})
    folder = str(job.folder(tmp_path / "jobs"))
    with get_context("fork").Pool(2) as pool:
        done = pool.starmap(jobs.execute, [(job, folder), (job, folder)])
    assert done == [folder, folder] and complete(folder)
    assert len(runs.read_text().splitlines()) == 1  # the job ran once
    assert read_output(folder)["square"] == 25.0
