"""What this machine lends a run: the cores this process may use and the memory available, and the
number of workers that follows from them.

A chapter's ``workers`` is, at every profile, :class:`Workers`: the cores this process may use
(:func:`cores`: ``os.sched_getaffinity``, which a container's or a ``taskset``'s limit narrows,
else ``os.cpu_count()``), capped so that that many workers' peak memory fits in the memory
available when the parameters resolve (:func:`available_mib`: ``/proc/meminfo``'s
``MemAvailable``, else ``os.sysconf``'s available pages). Each chapter declares the peak
resident memory of one worker at each profile, measured (its chapter module says how). Notebook
03's ``detector_threads`` is :class:`Threads`: the cores, at most the workers shared out among
the detectors that train side by side, at most the profile's own count (so that more cores never
change a detector).

How many workers run never changes a result of the runs they share out (the workers tests,
``tests/test_workers*.py``): ``workers`` is no part of what makes a run custom nor of any cache key,
and every results file records the workers it used (``provenance["machine"]``). A detector's
threads do change its numbers, so ``detector_threads`` below the profile's own count (a machine
with fewer cores, fewer ``workers``, less memory) makes the run custom
(:func:`thesislib.results.custom_changes`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable, Mapping

RULE = "the cores this process may use, capped by memory"  # how the tables show Workers
WORKERS_HELP = f"processes side by side (default: {RULE})"  # a chapter's help for its workers


def cores() -> int:
    """The cores this process may use: ``len(os.sched_getaffinity(0))``, else ``os.cpu_count()``, else 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no sched_getaffinity on this platform
        return max(1, os.cpu_count() or 1)


def available_mib(meminfo: str = "/proc/meminfo") -> float | None:
    """The memory available to new processes, in MiB: ``MemAvailable`` of ``/proc/meminfo``, else
    the available physical pages of ``os.sysconf``; ``None`` when neither tells."""
    try:
        with open(meminfo) as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return round(int(line.split()[1]) / 1024, 1)  # kB
    except (OSError, ValueError, IndexError):
        pass
    try:
        return round(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2 ** 20, 1)
    except (AttributeError, OSError, ValueError):
        return None


def machine_workers(peak_mib: float, *, n_cores: int | None = None, memory_mib: float | None = None) -> int:
    """The workers of this machine for workers that each peak at ``peak_mib`` MiB: :func:`cores`,
    at most as many as fit in :func:`available_mib` (when it is known), at least 1."""
    if not peak_mib > 0:
        raise ValueError(f"peak_mib must be positive, got {peak_mib!r}")
    n_cores = cores() if n_cores is None else n_cores
    memory_mib = available_mib() if memory_mib is None else memory_mib
    fit = n_cores if memory_mib is None else int(memory_mib // peak_mib)
    return max(1, min(n_cores, fit))


class FromMachine:
    """A profile's value that this machine decides when the parameters resolve (after the values
    that are fixed, then in ``stage`` order): ``value(resolved)`` of the parameters resolved so far."""

    stage = 0

    def value(self, resolved: Mapping[str, Any]) -> int:
        raise NotImplementedError


@dataclass(frozen=True)
class Workers(FromMachine):
    """``workers`` at one profile: :func:`machine_workers` of the measured peak memory of one worker."""

    peak_mib: float  # one worker's peak resident memory at this profile, measured (see the chapter module)
    stage = 0

    def __post_init__(self):
        if not (isinstance(self.peak_mib, (int, float)) and self.peak_mib > 0):
            raise ValueError(f"peak_mib must be a positive number of MiB, got {self.peak_mib!r}")

    def value(self, resolved: Mapping[str, Any]) -> int:
        return machine_workers(self.peak_mib)

    def __str__(self) -> str:
        return f"cores, ≤ memory / {self.peak_mib:g} MiB"


@dataclass(frozen=True)
class Threads(FromMachine):
    """Threads of each of the jobs that run side by side (``jobs(resolved)`` of them, at most
    ``workers``): :func:`cores`, at most ``workers`` shared out among them, at most ``most``, at
    least 1.

    ``most`` is the profile's own thread count: a job whose numbers depend on its threads (a
    detector's float32 sums, split across threads in another order) then gives the same numbers on
    every machine with that many cores or more; only a machine with fewer cores (or a run given
    fewer ``workers``) trains with fewer threads, and its results file records how many
    (:func:`record`)."""

    jobs: Callable[[Mapping[str, Any]], int] = lambda resolved: 1
    most: int = 64
    stage = 1  # after workers

    def value(self, resolved: Mapping[str, Any]) -> int:
        workers = int(resolved["workers"])
        side_by_side = max(1, min(int(self.jobs(resolved)), workers))
        return max(1, min(cores(), workers // side_by_side, self.most))

    def __str__(self) -> str:
        return f"cores, ≤ workers / jobs side by side, ≤ {self.most}"


def record(params: Mapping[str, Any]) -> dict[str, Any]:
    """What a results file keeps of the machine a run had: its cores, the memory available now,
    and the workers (and ``detector_threads``) the run used."""
    out: dict[str, Any] = {"cores": cores(), "available_mib": available_mib()}
    for name in ("workers", "detector_threads"):
        if name in params:
            out[name] = params[name]
    return out
