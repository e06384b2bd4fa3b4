"""thesislib.parallel: jobs in forked processes, one thread each, results in order."""

import os

import pytest
import torch

from thesislib.parallel import run_jobs, single_thread


def test_results_come_back_in_order_from_other_processes():
    data = list(range(7))  # closed over, not pickled: the workers are forked
    jobs = [lambda k=k: (data[k] ** 2, os.getpid(), torch.get_num_threads()) for k in data]
    out = run_jobs(jobs, workers=2)
    assert [v for v, _, _ in out] == [k * k for k in data]
    assert all(pid != os.getpid() for _, pid, _ in out)
    assert {threads for _, _, threads in out} == {1}


def test_one_worker_runs_here_on_one_thread_and_restores_the_count():
    before = torch.get_num_threads()
    out = run_jobs([lambda: (os.getpid(), torch.get_num_threads())] * 2, workers=1)
    assert out == [(os.getpid(), 1)] * 2
    assert torch.get_num_threads() == before


def test_a_failing_job_raises_here():
    def bad():
        raise ValueError("job failed")
    with pytest.raises(ValueError, match="job failed"):
        run_jobs([lambda: 1, bad], workers=2)


def test_workers_must_be_a_positive_integer():
    with pytest.raises(ValueError, match="workers"):
        run_jobs([lambda: 1], workers=0)


def test_single_thread_restores_on_error():
    before = torch.get_num_threads()
    with pytest.raises(RuntimeError):
        with single_thread():
            assert torch.get_num_threads() == 1
            raise RuntimeError
    assert torch.get_num_threads() == before
