"""thesislib.notebook.start, the one setup call of every notebook, and jobs.run_mapping."""

import numpy as np
import pytest

from test_frame import _scope
from thesislib import jobs
from thesislib.jobs import Executor, Job
from thesislib.notebook import start


def test_start_checks_the_parameters_then_opens_the_run_seeded(tmp_path):
    nb = start("08_close_calls", _scope("08_close_calls", results_dir=str(tmp_path), seed=3))
    assert nb.params["profile"] == "smoke" and nb.params["seed"] == 3 and nb.device == "cpu"
    assert nb.run.notebook == "08_close_calls" and nb.jobs == nb.data / "jobs"
    assert isinstance(nb.executor, Executor) and nb.executor.workers == nb.params["workers"]
    assert nb.rng.integers(1 << 30) == np.random.default_rng(3).integers(1 << 30)
    with pytest.raises(ValueError, match="seeed is not a parameter of 08_close_calls; did you mean seed"):
        start("08_close_calls", _scope("08_close_calls", seeed=3))
    assert start("01_graph_metrics", _scope("01_graph_metrics")).jobs is None  # no data_dir: no job folder


def test_a_real_data_source_is_prepared_by_its_chapter_before_the_run_opens(tmp_path):
    with pytest.raises(ValueError, match="data_root must be"):
        start("03_relationship_models", _scope("03_relationship_models", data_source="vmrd"))
    nb = start("03_relationship_models", _scope("03_relationship_models"))
    assert nb.run.name == "03_relationship_models" and nb.params["data_root"] is None


def test_run_mapping_keeps_the_keys_in_order(tmp_path):
    planned = {"b": Job(jobs.probe, {"x": 2}), "a": Job(jobs.probe, {"x": 3})}
    out = jobs.run_mapping(planned, tmp_path / "jobs", Executor("local", workers=1))
    assert list(out) == ["b", "a"] and [o["square"] for o in out.values()] == [4.0, 9.0]


def test_run_mapping_keeps_tuples_and_runs_a_job_listed_twice_once(tmp_path):
    job = Job(jobs.probe, {"x": 4})
    out = jobs.run_mapping({"a": (job, job), "b": [job]}, tmp_path / "jobs", Executor("local", workers=1))
    assert isinstance(out["a"], tuple) and [o["square"] for o in out["a"]] == [16.0, 16.0]
    assert out["b"][0]["square"] == 16.0 and len(list((tmp_path / "jobs").glob("probe-*"))) == 1
