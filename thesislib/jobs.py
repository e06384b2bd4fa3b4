"""Independent runs as jobs whose outputs are folders: on this machine, or on a SLURM cluster.

A **job** is a module-level function of a small spec (:class:`Job`): ``function(spec) -> dict``.
Its content key (:meth:`Job.key`) hashes the function's name, the spec, the source of every
thesislib module that a call of the function runs: its module's imports (the rule of the data
caches, :func:`thesislib.codehash.source_digest`) and those of its own body
(:func:`thesislib.codehash.call_digest`), and the environment (the lock and the CPU kernels'
instruction set, :mod:`thesislib.environment`), and names the job's output folder under a root. :func:`run` drops the
jobs whose folder is complete, runs the rest on an executor, and reads every result back from the
folders, never from the processes' returns, so that a rerun after a killed, preempted or timed-out
job runs only the jobs that are missing. A folder is written whole or not at all: the outputs go to
a temporary folder beside it, which is renamed into place last.

What a job returns is a flat ``dict``: numpy arrays (written to ``arrays.npz``, or past 64 MiB each
to a ``<name>.npy`` that is read back memory-mapped), ``state_dict``\\ s
of torch modules (``<name>.pt``, read back with ``weights_only=True``) and JSON values
(``values.json``). A job must rebuild its inputs from its spec (a data set from its cache folder,
say): under ``submitit-local`` and ``slurm`` it runs in another process, on another machine.

The executors (:data:`EXECUTORS`, the notebooks' option ``executor``):

- ``local``: forked processes on this machine, ``workers`` at a time, one thread each
  (:func:`thesislib.parallel.run_jobs`);
- ``submitit-debug``: submitit's in-process executor, for tests and a debugger;
- ``submitit-local``: submitit's local executor, one subprocess per job, ``workers`` at a time;
- ``slurm``: submitit's SLURM executor, one job array submitted whole (the cluster's scheduler
  decides how many run at once), with ``slurm_partition``,
  ``slurm_gpus_per_job``, ``slurm_cpus_per_job`` and ``slurm_minutes``; logs under
  ``executor_folder`` (on the shared filesystem). It is refused before any work where ``sbatch``
  is not on the path. On the compute node a job's torch threads are its allocation's CPUs, and
  its device is chosen there, not on the login node that submits.

submitit writes the submitted call and its return as pickles in ``executor_folder``, which our own
process writes and reads in a folder the user owns: the one exception to the conventions' rule that
no pickles other than ``state_dict``\\ s are read. Our outputs are never pickles.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import importlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .arguments import integer
from .codehash import call_digest
from .environment import environment_key
from .profiles import EXECUTORS, check_executor
from .results import cpu_record, jsonable

__all__ = ["EXECUTORS", "Executor", "Job", "complete", "current_folder", "default_root", "execute", "probe", "read_output",
           "relative", "run", "run_mapping", "slurm_submit", "write_output"]
DONE = "done.json"
LARGE_BYTES = 64 * 2 ** 20  # arrays above this size get a .npy file of their own, read memory-mapped


def _qualified(function: Callable) -> str:
    name = f"{function.__module__}:{function.__qualname__}"
    module = importlib.import_module(function.__module__)
    if "<" in function.__qualname__ or getattr(module, function.__qualname__, None) is not function:
        raise ValueError(f"a job's function must be defined at the top level of its module (importable as "
                         f"module:name), got {name}")
    return name


@dataclass(frozen=True)
class Job:
    """One independent run: ``function(spec) -> dict`` (module-level), ``spec`` JSON values."""

    function: Callable[[dict], dict]
    spec: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        _qualified(self.function)
        try:
            json.dumps(jsonable(dict(self.spec)), allow_nan=False)
        except (TypeError, ValueError) as error:
            raise ValueError(f"a job's spec must hold JSON values only: {error}") from None

    @property
    def name(self) -> str:
        return _qualified(self.function)

    @functools.cached_property
    def _key(self) -> str:
        digest = hashlib.sha256(json.dumps({"function": self.name, "spec": jsonable(dict(self.spec))},
                                           sort_keys=True).encode())
        digest.update(call_digest(self.function).encode())
        digest.update(environment_key().encode())
        return digest.hexdigest()[:16]

    def key(self) -> str:
        """16 hex digits of the function, the spec, the code a call of the function runs (its
        module's imports and those of its own body: :func:`thesislib.codehash.call_digest`) and the
        environment (the lock's hash and the CPU kernels' instruction set:
        :func:`thesislib.environment.environment_key`, so that an output made under other libraries
        or kernels is run again, never read back), taken once per job (an edit made later does not
        move its folder)."""
        return self._key

    def folder(self, root) -> Path:
        return Path(root) / f"{self.function.__name__}-{self.key()}"


def default_root() -> Path:
    """Where job folders go unless a caller says otherwise: ``data/jobs`` of the repository (the
    notebooks use ``<data_dir>/jobs``)."""
    from .results import repo_root

    return repo_root() / "data" / "jobs"


def relative(path) -> str:
    """``path`` relative to the repository root when it lies inside it (so that a spec, and the key
    of its job, do not depend on where the repository was cloned), else absolute."""
    from .results import repo_root

    path, root = Path(path).resolve(), repo_root().resolve()
    return path.relative_to(root).as_posix() if path.is_relative_to(root) else path.as_posix()


def complete(folder) -> bool:
    """Whether a job's output folder is whole (its ``done.json`` is the last file written)."""
    return (Path(folder) / DONE).is_file()


def _is_state_dict(value) -> bool:
    import torch

    return isinstance(value, Mapping) and bool(value) and all(torch.is_tensor(v) for v in value.values())


def write_output(folder, result: Mapping[str, Any], about: Mapping[str, Any]) -> Path:
    """Write a job's ``result`` (the module's doc) into ``folder``, whole or not at all."""
    import torch

    folder = Path(folder)
    if not isinstance(result, Mapping):
        raise ValueError(f"a job must return a dict, got {type(result).__name__}")
    folder.parent.mkdir(parents=True, exist_ok=True)
    temporary = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        arrays = {k: v for k, v in result.items() if isinstance(v, np.ndarray)}
        states = {k: v for k, v in result.items() if k not in arrays and _is_state_dict(v)}
        values = {k: v for k, v in result.items() if k not in arrays and k not in states}
        large = {k for k, v in arrays.items() if v.nbytes > LARGE_BYTES}
        if len(arrays) > len(large):
            np.savez(temporary / "arrays.npz", **{k: v for k, v in arrays.items() if k not in large})
        for k in large:  # read back memory-mapped: a reader pays only for the pages it touches
            np.save(temporary / f"{k}.npy", arrays[k], allow_pickle=False)
        for k, state in states.items():
            torch.save({name: t.detach().cpu() for name, t in state.items()}, temporary / f"{k}.pt")
        (temporary / "values.json").write_text(json.dumps(jsonable(values), indent=1) + "\n")
        (temporary / DONE).write_text(json.dumps(jsonable(dict(about)), indent=1) + "\n")
        if folder.exists():  # an incomplete folder of a killed job: replaced
            shutil.rmtree(folder)
        os.replace(temporary, folder)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise
    return folder


def read_output(folder) -> dict[str, Any]:
    """A complete job folder's result, as its function returned it (arrays, state dicts, values)."""
    import torch

    folder = Path(folder)
    if not complete(folder):
        raise FileNotFoundError(f"{folder} holds no complete job output (no {DONE}); run the notebook again to "
                                "redo the job")
    out = json.loads((folder / "values.json").read_text())
    if (folder / "arrays.npz").is_file():
        with np.load(folder / "arrays.npz", allow_pickle=False) as data:
            out.update({k: data[k] for k in data.files})
    for path in sorted(folder.glob("*.npy")):
        out[path.stem] = np.load(path, mmap_mode="c", allow_pickle=False)  # copy-on-write: writable, lazy
    for path in sorted(folder.glob("*.pt")):
        out[path.stem] = torch.load(path, weights_only=True)
    return out


def _threads_of_allocation() -> int:
    """In a job that submitit sent to SLURM, torch uses the job's CPUs; elsewhere one thread (as
    ``thesislib.parallel``), also for local jobs started inside someone's SLURM allocation."""
    slurm = os.environ.get("SUBMITIT_EXECUTOR") == "slurm"
    return int(os.environ.get("SLURM_CPUS_PER_TASK", "1")) if slurm else 1


_CURRENT: Path | None = None  # the output folder of the job this process runs


def current_folder() -> Path | None:
    """The output folder of the job running in this process (``None`` outside a job): a long job
    keeps its resumable training state beside it (:func:`thesislib.training.resume_for`)."""
    return _CURRENT


@contextlib.contextmanager
def _held(folder: Path):
    """The lock of a job's output folder, a file beside it: a process that starts a job another
    process is running (notebook 09 beside notebook 03, which trains the models 09 reads) waits
    for it, then finds the output complete. Where the filesystem has no ``flock`` (some cluster
    filesystems), there is no lock, as before."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.parent / f".lock-{folder.name}", "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX)
            held = True
        except OSError:
            held = False
        try:
            yield
        finally:
            if held:
                fcntl.flock(handle, fcntl.LOCK_UN)


def execute(job: Job, folder: str) -> str:
    """Run one job and write its output ``folder`` (what every executor calls), unless it is
    complete, also after waiting for another process that runs the same job. The folder is named
    once, by the caller, so that a module edited while jobs run cannot send the output elsewhere."""
    if complete(folder):
        return str(folder)
    with _held(Path(folder)):
        if complete(folder):  # the other process ran it
            return str(folder)
        return _execute(job, folder)


def _execute(job: Job, folder: str) -> str:
    global _CURRENT
    import socket

    import torch

    from .parallel import threads

    start = time.perf_counter()
    _CURRENT = Path(folder)
    try:
        with threads(_threads_of_allocation()):  # the caller's own count afterwards (submitit-debug runs here)
            result = job.function(dict(job.spec))
            used = torch.get_num_threads()
    finally:
        _CURRENT = None

    write_output(folder, result, {"function": job.name, "spec": dict(job.spec), "key": job.key(),
                                  "seconds": time.perf_counter() - start, "host": socket.gethostname(),
                                  "threads": used,  # the job's; a detector trains on its own detector_threads
                                  "cpu": cpu_record(),  # float32 sums in another order on another instruction set
                                  "cuda": torch.cuda.get_device_name() if torch.cuda.is_initialized() else None})
    for state in Path(folder).parent.glob(f".{Path(folder).name}.*.resume.pt*"):  # its training is in the folder now
        state.unlink(missing_ok=True)
    return str(folder)


@dataclass(frozen=True)
class Executor:
    """Where :func:`run` sends the jobs (the notebooks' options of the same names)."""

    executor: str = "local"
    workers: int = 1
    executor_folder: str | None = None  # submitit's logs and pickles; default: <root>/.submitit
    slurm_partition: str | None = None
    slurm_gpus_per_job: int = 1
    slurm_cpus_per_job: int = 4
    slurm_minutes: int = 120

    def __post_init__(self):
        check_executor("executor", self.executor)
        integer("workers", self.workers, low=1)
        integer("slurm_gpus_per_job", self.slurm_gpus_per_job, low=0)
        integer("slurm_cpus_per_job", self.slurm_cpus_per_job, low=1)
        integer("slurm_minutes", self.slurm_minutes, low=1)

    @classmethod
    def of(cls, params: Mapping[str, Any]) -> "Executor":
        """The executor a notebook's resolved parameters name (its executor options and workers)."""
        return cls(**{k: params[k] for k in ("executor", "executor_folder", "slurm_partition", "slurm_gpus_per_job",
                                             "slurm_cpus_per_job", "slurm_minutes")}, workers=params.get("workers", 1))


def run_mapping(jobs, root, executor: Executor | None = None, device=None):
    """:func:`run` of every :class:`Job` in ``jobs`` -- a mapping ``{key: job}``, or mappings and
    lists nested to any depth with jobs as leaves -- each output in its job's place: the same
    structure with outputs for jobs, the jobs run in the order they appear (a notebook keeps its
    names instead of zipping lists back together)."""
    leaves: list[Job] = []

    def collect(node):
        if isinstance(node, Job):
            leaves.append(node)
        elif isinstance(node, Mapping):
            for value in node.values():
                collect(value)
        elif isinstance(node, (list, tuple)):
            for value in node:
                collect(value)
        else:
            raise TypeError(f"jobs must hold Jobs in mappings and lists; got a {type(node).__name__}")

    collect(jobs)
    outputs = iter(run(leaves, root, executor, device))

    def rebuild(node):
        if isinstance(node, Job):
            return next(outputs)
        if isinstance(node, Mapping):
            return {key: rebuild(value) for key, value in node.items()}
        return type(node)(rebuild(value) for value in node) if isinstance(node, tuple) else [rebuild(v) for v in node]

    return rebuild(jobs)


def run(jobs: Sequence[Job], root, executor: Executor | None = None, device=None) -> list[dict[str, Any]]:
    """Run the ``jobs`` whose folders under ``root`` are not complete, on ``executor``, and return
    every job's result read back from its folder, in order. ``device`` (a CUDA one) makes the
    ``local`` executor run the jobs here in turn, as :func:`thesislib.parallel.run_jobs` does."""
    executor = executor or Executor()
    root = Path(root)
    folders = [str(job.folder(root)) for job in jobs]  # named once: the same folders are written and read
    todo = list({folder: (job, folder) for job, folder in zip(jobs, folders)
                 if not complete(folder)}.values())  # a job listed twice runs once
    if todo:
        _submit(todo, root, executor, device)
    return [read_output(folder) for folder in folders]


def _attempt(job: Job, folder: str) -> str | None:
    """:func:`execute`, its failure returned as text (so that the jobs after it still run)."""
    try:
        execute(job, folder)
        return None
    except Exception as error:  # noqa: BLE001 -- raised by the caller once every job has run
        return f"{job.folder('.').name}: {type(error).__name__}: {error}"


def _submit(todo: list[tuple[Job, str]], root: Path, ex: Executor, device) -> None:
    if ex.executor == "local":
        from .parallel import run_jobs

        try:
            failures = run_jobs([lambda job=job, folder=folder: _attempt(job, folder) for job, folder in todo],
                                ex.workers, device)
        except BaseException:
            # a process that died took the pool down with it, and with it any job half-way through writing
            # its output: every process of the pool is gone, so their temporary folders go too
            for _, folder in todo:
                for partial in Path(folder).parent.glob(f".{Path(folder).name}.*"):
                    shutil.rmtree(partial, ignore_errors=True)
            raise
        _raise_failures(failures)
        return
    import submitit

    logs = Path(ex.executor_folder or root / ".submitit")
    if ex.executor == "submitit-debug":
        pool = submitit.DebugExecutor(folder=logs)
        _raise_failures(_wait([pool.submit(execute, job, folder) for job, folder in todo]))
        return
    if ex.executor == "submitit-local":
        import torch

        pool = submitit.LocalExecutor(folder=logs)
        gpu = torch.cuda.is_available()
        # submitit hides every GPU from a local job unless it is given some, and gives each job the
        # first ones: on a GPU the jobs take turns, as the local executor's do
        pool.update_parameters(timeout_min=ex.slurm_minutes, gpus_per_node=ex.slurm_gpus_per_job if gpu else 0)
        step, failures = 1 if gpu else ex.workers, []
        for start in range(0, len(todo), step):  # at most `workers` subprocesses at a time
            failures += _wait([pool.submit(execute, job, folder) for job, folder in todo[start:start + step]])
        _raise_failures(failures)
        return
    _raise_failures(_wait(slurm_submit(todo, logs, ex)))


def _wait(handles: list) -> list[str | None]:
    """Wait for every handle, failed or not, so that no job is still running when the caller
    returns (a rerun would otherwise submit it a second time): each one's failure, or ``None``."""
    failures = []
    for handle in handles:
        try:
            handle.result()
            failures.append(None)
        except Exception as error:  # noqa: BLE001 -- raised once every job is done
            failures.append(f"{type(error).__name__}: {error}")
    return failures


def _raise_failures(failures: list[str | None]) -> None:
    failed = [f for f in failures if f is not None]
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(failures)} job(s) failed (the others are done); the first: "
                           f"{failed[0]}")


def slurm_submit(todo: list[tuple[Job, str]], logs, ex: Executor) -> list:
    """Submit ``(job, folder)`` pairs as one SLURM job array (submitit), without waiting: the handles."""
    import submitit

    pool = submitit.AutoExecutor(folder=logs, cluster="slurm")
    partition = {"slurm_partition": ex.slurm_partition} if ex.slurm_partition else {}
    pool.update_parameters(timeout_min=ex.slurm_minutes, gpus_per_node=ex.slurm_gpus_per_job,
                           cpus_per_task=ex.slurm_cpus_per_job, tasks_per_node=1, nodes=1,
                           slurm_array_parallelism=len(todo), **partition)  # the cluster's scheduler limits it
    with pool.batch():  # one job array
        return [pool.submit(execute, job, folder) for job, folder in todo]


def probe(spec: dict) -> dict:
    """A job that checks an executor: ``x`` squared, the process, its host and its torch threads.
    With ``die_once`` (a file path) the first call creates the file and kills its own process
    midway, as a preempted or timed-out job would die, so that a rerun must redo it; with
    ``fail`` it raises; with ``count`` (a file path) each call adds a line to it, after sleeping
    ``sleep`` seconds."""
    import socket

    import torch

    if spec.get("count"):
        time.sleep(float(spec.get("sleep", 0)))
        with open(spec["count"], "a") as handle:
            handle.write(f"{os.getpid()}\n")
    if spec.get("fail"):
        raise ValueError("the probe was asked to fail")
    marker = spec.get("die_once")
    if marker and not Path(marker).exists():
        Path(marker).write_text("died once\n")
        os._exit(1)
    return {"square": float(spec.get("x", 0)) ** 2, "pid": os.getpid(), "host": socket.gethostname(),
            "threads": torch.get_num_threads(), "values": np.arange(3.0) * float(spec.get("x", 0))}
