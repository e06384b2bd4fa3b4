"""The environment key: what made a cached output besides the code and its inputs.

A cached output (a job's folder, :meth:`thesislib.jobs.Job.key`; an executed copy of a notebook,
``tools/execute_notebooks.py``) is served only to a run under the same libraries and the same CPU
kernels, since float32 sums in another order under another instruction set and a trained model
amplifies the last bits. The key holds:

- the lock (:func:`lock_hash`): the sha256 of ``environment.lock`` at the repository root, which
  pins every installed distribution; where there is no lock (an installed copy of thesislib), the
  installed distributions' names and versions;
- the kernels' instruction set (:func:`kernels`): what a results file records of it
  (:func:`thesislib.results.kernels_isa`: torch's CPU capability and the limits set on the
  kernels, such as ``make book ISA=avx2``'s). Torch is imported for it only when a key is asked
  for (jobs run torch anyway); ``import thesislib`` stays light.

It computes nothing in a result, so it is one of :data:`thesislib.codehash.INFRASTRUCTURE`.
"""

from __future__ import annotations

import functools
import hashlib
import json
from importlib import metadata
from pathlib import Path
from typing import Any

LOCK = "environment.lock"
PROJECT = "thesislib"
_ROOT = Path(__file__).resolve().parent.parent  # the folder that holds the package: the repository


def _normal(name: str) -> str:
    return name.lower().replace("_", "-").replace(".", "-")


@functools.lru_cache(maxsize=1)
def installed() -> tuple[tuple[str, str], ...]:
    """The installed distributions other than thesislib itself, ``(name, version)`` sorted by
    normalised name (read once per process)."""
    found = {}
    for dist in metadata.distributions():
        name = dist.metadata["Name"]
        if name and _normal(name) != PROJECT:
            found[_normal(name)] = dist.version
    return tuple(sorted(found.items()))


def lock_hash(root: str | Path | None = None) -> str:
    """``"lock:<sha256>"`` of ``environment.lock`` under ``root`` (default: the repository that
    holds this package); ``"installed:<sha256>"`` of :func:`installed` where there is no lock."""
    path = Path(root if root is not None else _ROOT) / LOCK
    try:
        return "lock:" + hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        text = "\n".join(f"{name}=={version}" for name, version in installed())
        return "installed:" + hashlib.sha256(text.encode()).hexdigest()


def kernels() -> dict[str, Any]:
    """The CPU kernels' instruction set and its limits (:func:`thesislib.results.kernels_isa`,
    torch imported for it)."""
    from .results import kernels_isa

    return kernels_isa(load=True)


def environment(root: str | Path | None = None) -> dict[str, Any]:
    """What the key is made of: ``{"lock": lock_hash(root), "kernels": kernels()}``."""
    return {"lock": lock_hash(root), "kernels": kernels()}


def environment_key(root: str | Path | None = None) -> str:
    """16 hex digits of :func:`environment`: the part of every cache key that names the libraries
    and the kernels that made an output."""
    text = json.dumps(environment(root), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
