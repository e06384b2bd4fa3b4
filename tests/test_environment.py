"""The environment key (thesislib.environment): the lock's hash and the CPU kernels' instruction set
in every job's key and in the key of every executed notebook (tools/execute_notebooks.py), so that an output made under another
lock or other kernels is refused and made again, never served."""

import importlib.util
import json
import subprocess
import sys
from importlib import metadata

import pytest

from conftest import ROOT
from thesislib import environment, results
from thesislib.jobs import Job, probe, run

spec = importlib.util.spec_from_file_location("execute_notebooks", ROOT / "tools" / "execute_notebooks.py")
execute_notebooks = importlib.util.module_from_spec(spec)
spec.loader.exec_module(execute_notebooks)

AVX512 = {"kernels": "AVX512", "limits": {}}
AVX2 = {"kernels": "AVX2", "limits": {"ATEN_CPU_CAPABILITY": "avx2"}}


@pytest.fixture
def made_under(monkeypatch):
    """Set the environment a key sees: ``made_under(lock, kernels)``."""
    def set_to(lock: str, kernels: dict):
        monkeypatch.setattr(environment, "lock_hash", lambda root=None: lock)
        monkeypatch.setattr(environment, "kernels", lambda: kernels)
    return set_to


def test_the_key_is_the_lock_file_and_the_kernels_results_records(tmp_path, monkeypatch):
    (tmp_path / "environment.lock").write_text("numpy==2.4.6 \\\n    --hash=sha256:" + "0" * 64 + "\n")
    first = environment.lock_hash(tmp_path)
    assert first.startswith("lock:") and environment.lock_hash(tmp_path) == first
    (tmp_path / "environment.lock").write_text("numpy==2.4.7 \\\n    --hash=sha256:" + "0" * 64 + "\n")
    assert environment.lock_hash(tmp_path) != first
    assert environment.lock_hash(ROOT) == environment.lock_hash()  # the repository that holds the package
    # no lock: the installed distributions' names and versions
    assert environment.lock_hash(tmp_path / "none").startswith("installed:")
    assert ("numpy", metadata.version("numpy")) in environment.installed()
    assert environment.kernels() == results.kernels_isa(load=True)  # the one function results.py records
    assert environment.kernels()["kernels"] == results.cpu_record()["kernels"]  # torch is loaded here
    key = environment.environment_key()
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "SSE41")  # a limit on the kernels moves the key by itself
    assert environment.environment_key() != key and environment.kernels()["limits"]["ONEDNN_MAX_CPU_ISA"] == "SSE41"


def test_importing_the_key_imports_no_torch():
    code = "import sys, thesislib.environment; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"


def test_a_job_made_under_another_lock_or_other_kernels_is_run_again(tmp_path, made_under):
    root, count = tmp_path / "jobs", tmp_path / "count"

    def runs(lock, kernels) -> tuple[int, str]:
        made_under(lock, kernels)
        job = Job(probe, {"x": 3, "count": str(count)})  # a new Job: its key is taken once per job
        assert run([job], root)[0]["square"] == 9.0
        return len(count.read_text().splitlines()), job.folder(root).name

    first = runs("lock:a", AVX512)
    assert runs("lock:a", AVX512) == first  # the same environment: read back, not run again
    other_lock = runs("lock:b", AVX512)
    assert other_lock[0] == 2 and other_lock[1] != first[1]  # another lock: refused, run again
    other_kernels = runs("lock:a", AVX2)
    assert other_kernels[0] == 3 and other_kernels[1] not in (first[1], other_lock[1])  # other kernels too
    assert runs("lock:a", AVX512) == (3, first[1])  # back under the first: its own output again


def test_the_books_executed_copy_under_another_lock_or_other_kernels_executes_again(tmp_path, made_under):
    name, out = "01_graph_metrics", tmp_path / "executed"

    def current(lock, kernels, stamp_it=False):
        made_under(lock, kernels)
        key = execute_notebooks.execution_key(name, "book", ROOT)
        if stamp_it:  # what tools/execute_notebooks.py writes after a run under this environment
            copy = out / "notebooks" / f"{name}.ipynb"
            copy.parent.mkdir(parents=True, exist_ok=True)
            written = "results/full/01_graph_metrics.json"  # a committed file stands for the run's
            copy.write_text(json.dumps({"cells": [], "metadata": {"thesislib": {"execution": {
                "key": key, "profile": "book", "results": {written: execute_notebooks._sha256(ROOT / written)}}}},
                "nbformat": 4, "nbformat_minor": 5}))
        return execute_notebooks.is_current(name, "book", key, out, ROOT)

    assert current("lock:a", AVX512, stamp_it=True)  # served under the same environment
    assert not current("lock:b", AVX512)  # another lock: refused, executed again
    assert not current("lock:a", AVX2)  # other kernels too
    assert current("lock:a", AVX512)
    made_under("lock:a", AVX512)
    assert (execute_notebooks.execution_key(name, "book", ROOT)
            != execute_notebooks.execution_key(name, "smoke", ROOT))  # the profile still counts
