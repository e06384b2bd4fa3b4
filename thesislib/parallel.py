"""Independent training runs side by side: one process per core, one thread per process.

The models of Chapter 3 are small: on two cores, torch's second thread speeds one training step of
a relationship module up by far less than twice (their tensors are too small to share well), while
two single-threaded processes, one per core, do about twice the work of one. So notebook 03 trains
its independent runs -- the two detectors, the seeds and the ablation's variants -- in ``workers``
forked processes that each use one thread (``benchmarks/bench_chapter3_runs.py`` measures the
ratio). Two processes that each take both cores slow each other down many times over; one thread
each does not. The price: a lone job (one detector, ``workers=1``) also trains on one thread.

- :func:`single_thread` -- a context in which torch computes on one thread. Every cached run
  trains and is scored in it (:func:`~thesislib.binpicking.pipeline.relation_job`,
  :func:`~thesislib.binpicking.detection.detector_cache.cached_detector`), in a worker or not, so a run's
  numbers do not depend on how many ran beside it; :func:`threads` sets another fixed count.
- :func:`run_jobs` -- call each job, ``workers`` at a time, in forked processes (the jobs are
  closures over data already in memory, which the processes share until they write to it), and
  return the results in order. With one worker, or on a GPU, the jobs run here, one after the
  other. (Forking is Linux's way; where a platform has no fork, use ``workers=1``.)
"""

from __future__ import annotations

import contextlib
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Callable, Sequence, TypeVar

import torch

from .arguments import integer

T = TypeVar("T")
_JOBS: Sequence[Callable] | None = None  # what the forked workers call, by index


@contextlib.contextmanager
def threads(n: int):
    """torch on ``n`` threads inside the block; the previous thread count after it."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def single_thread():
    """torch on one thread inside the block; the previous thread count after it."""
    return threads(1)


def _call(k: int):
    with single_thread():
        return _JOBS[k]()


def run_jobs(jobs: Sequence[Callable[[], T]], workers: int, device=None) -> list[T]:
    """``[job() for job in jobs]``, each on one thread, ``workers`` processes at a time (forked
    from this one, so a job may be any closure; its result must pickle). On a CUDA ``device`` the
    jobs run here in turn: one GPU is not shared between processes."""
    global _JOBS
    integer("workers", workers, low=1)
    jobs = list(jobs)
    if workers == 1 or len(jobs) <= 1 or (device is not None and torch.device(device).type == "cuda"):
        with single_thread():
            return [job() for job in jobs]
    if _JOBS is not None:
        raise RuntimeError("run_jobs is not re-entrant: a job may not call it")
    _JOBS = jobs
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=get_context("fork")) as pool:
            return list(pool.map(_call, range(len(jobs))))
    finally:
        _JOBS = None
