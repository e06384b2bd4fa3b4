"""The notebook-level options of the chapter objects (:class:`Option`: a data folder, a data source,
where the independent runs go), whose default is the same at every profile, checked when a
notebook's parameters are resolved; and the executor options every notebook accepts
(:data:`EXECUTOR_OPTIONS`, run by :mod:`thesislib.jobs`)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable

from .arguments import integer


def non_empty_path(name: str, value: Any) -> str:
    """``value`` when it is a non-empty path string, else a ``ValueError`` naming ``name``."""
    if not isinstance(value, (str, os.PathLike)) or not str(value):
        raise ValueError(f"{name} must be a non-empty path, got {value!r}")
    return str(value)


@dataclass(frozen=True)
class Option:
    """A notebook-level parameter whose default is the same at every profile (a data folder, a data
    source), checked when the parameters are resolved: ``choices`` (strings), else ``check``
    (``check(name, value)`` returns the value or raises ``ValueError`` naming ``name``); ``None``
    passes when the annotation is ``Optional[...]``."""

    default: Any
    help: str
    annotation: str = "str"  # as the parameters cell writes it: "str", "Optional[str]"
    choices: tuple[str, ...] | None = None
    check: Callable[[str, Any], Any] | None = None

    def validate(self, name: str, value: Any) -> Any:
        if value is None and self.annotation.startswith("Optional"):
            return None
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{name} must be one of {', '.join(self.choices)}; got {value!r}")
        if self.check is not None:
            return self.check(name, value)
        if self.annotation == "str" and not isinstance(value, str):
            raise ValueError(f"{name} must be a string, got {value!r}")
        return value


EXECUTORS = ("local", "submitit-debug", "submitit-local", "slurm")  # thesislib.jobs runs them


def check_executor(name: str, value: Any) -> str:
    """``value`` when it is one of :data:`EXECUTORS` that can run here (``slurm`` needs ``sbatch``)."""
    if value not in EXECUTORS:
        raise ValueError(f"{name} must be one of {', '.join(EXECUTORS)}; got {value!r}")
    import shutil

    if value == "slurm" and shutil.which("sbatch") is None:
        raise ValueError(f"{name} 'slurm' needs SLURM's sbatch on the path, and it is not here; use 'local' (this "
                         "machine) or run the notebook on the cluster's login node")
    return value


def _positive(name: str, value: Any) -> int:
    return integer(name, value, low=1)


def _optional_path(name: str, value: Any) -> str | None:
    return None if value is None else non_empty_path(name, value)


# Where a notebook's independent runs go (thesislib.jobs): every notebook accepts these, and like
# workers they do not make a run custom. A notebook whose runs do not go through the job interface
# yet (Chapter.jobs False) refuses any executor but local.
EXECUTOR_OPTIONS = {
    "executor": Option("local", "where independent runs go: local (processes here) | submitit-debug | submitit-local "
                       "| slurm (thesislib.jobs)", check=check_executor),
    "executor_folder": Option(None, "submitit's logs and job files, on a filesystem the compute nodes share; None: "
                              "data/jobs/.submitit", annotation="Optional[str]", check=_optional_path),
    "slurm_partition": Option(None, "the SLURM partition of the jobs (None: the cluster's default)",
                              annotation="Optional[str]", check=_optional_path),
    "slurm_gpus_per_job": Option(1, "GPUs per SLURM job", annotation="int",
                                 check=lambda name, v: integer(name, v, low=0)),
    "slurm_cpus_per_job": Option(4, "CPUs per SLURM job (its torch threads)", annotation="int", check=_positive),
    "slurm_minutes": Option(120, "wall-clock limit of each SLURM or submitit-local job, in minutes", annotation="int",
                            check=_positive),
}
