"""A notebook's results do not depend on the executor of its jobs.

A notebook at ``smoke`` runs twice, its jobs once on ``local`` (forked processes) and once on
``submitit-local`` (one subprocess per job), each with its own fresh ``data_dir`` so that neither
reads the other's data or job folders; their metrics must agree, timings aside. They are marked
``cluster`` and run in ``make test-cluster``; ``make test`` runs submitit-local on small jobs only
(``tests/test_jobs.py``), since notebook 06 on it alone took 105 s of the 7 minutes that ``make
test`` may take. Notebook 05 is not among them: its runs stop at a budget of seconds, so two runs of it differ by the machine's
timing whatever the executor.
"""

import json
import os
import subprocess
import sys

import pytest

from thesislib.results import repo_root

# timings, keys (which name each run's data_dir), and the closing summaries (worded from the metrics, timings
# included: notebook 07 says how many times slower an arm trains)
TIMINGS = ("seconds", "elapsed_s", "started", "finished", "key", "seconds_per_epoch", "predict_ms_per_pair",
           "inference_time_vs_n", "summary")


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def _start(tmp_path, notebook, executor):
    out = tmp_path / executor
    out.mkdir(parents=True)
    command = [sys.executable, "-m", "papermill", f"notebooks/{notebook}.ipynb", str(out / "run.ipynb"),
               "-p", "profile", "smoke", "-p", "executor", executor, "-p", "data_dir", str(out / "data"),
               "-p", "results_dir", str(out / "results"), "-p", "executor_folder", str(out / "logs")]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return out, subprocess.Popen(command, cwd=repo_root(), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)


def _metrics(notebook, started):
    out, process = started
    _, stderr = process.communicate()
    assert process.returncode == 0, stderr[-3000:]
    record = json.loads((out / "results" / "smoke" / f"{notebook}.json").read_text())
    assert list((out / "data" / "jobs").glob("*/done.json"))  # the runs went through thesislib.jobs
    return _without_timings(record["metrics"])


def _run(tmp_path, notebook, executor):
    return _metrics(notebook, _start(tmp_path, notebook, executor))


@pytest.mark.cluster
@pytest.mark.parametrize("notebook", ["03_relationship_models", "06_vehicle_distances", "07_spherical_distances",
                                      "08_close_calls", "09_picking_order"])
def test_the_notebooks_give_the_same_metrics_on_local_and_submitit_local(tmp_path, notebook):
    assert _run(tmp_path, notebook, "local") == _run(tmp_path, notebook, "submitit-local")
