"""Results files of the notebooks, written atomically with their provenance.

Each notebook ends by writing ``<results_dir>/<profile>/<notebook>.json`` holding the resolved
parameters, the chapter's metrics and where they came from (git revision, package versions,
device, timings). The book's thesis-vs-reproduction page is built from these files.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import __version__

PACKAGES = ("numpy", "scipy", "networkx", "sympy", "matplotlib", "torch", "torchvision", "pybullet",
            "opencv-python-headless", "pycocotools")


def repo_root(start: str | os.PathLike | None = None) -> Path:
    """The companion's root: the nearest folder above ``start`` (default: the working directory)
    holding both ``_config.yml`` and ``thesislib/``; else the folder that holds this package."""
    here = Path(start or os.getcwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "_config.yml").is_file() and (folder / "thesislib").is_dir():
            return folder
    return Path(__file__).resolve().parent.parent


def resolve_results_dir(results_dir: str | os.PathLike) -> Path:
    """Relative results folders are taken from the repository root, so a notebook writes to the
    same place whether it runs from ``notebooks/`` (the book, nbmake) or from the root (papermill)."""
    path = Path(results_dir)
    return path if path.is_absolute() else repo_root() / path


def jsonable(value: Any) -> Any:
    """Plain JSON types from numpy scalars/arrays, tuples and paths; NaN and infinities become None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot write {type(value).__name__} to a results file")


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; results are meant to be read by all
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_npz(path: str | os.PathLike, arrays: dict) -> Path:
    """``np.savez_compressed`` to a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez_compressed(tmp, **arrays)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=repo_root(), capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def provenance(device: str, started: float) -> dict[str, Any]:
    """Where a result came from: git revision and dirty flag, versions, device and timings."""
    packages = {}
    for name in PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    # results files themselves (results/) do not make the source tree dirty
    status = _git("status", "--porcelain", "--", ".", ":(exclude)results")
    return {
        "git_rev": _git("rev-parse", "HEAD") or "unknown",
        "git_dirty": None if status is None else bool(status),
        "thesislib_version": __version__,
        "packages": packages,
        "device": device,
        "started": datetime.fromtimestamp(started, timezone.utc).isoformat(timespec="seconds"),
        "elapsed_s": round(time.time() - started, 3),
    }


class Run:
    """A notebook's run: created right after its parameters are resolved, closed by :meth:`write`.

    >>> run = Run("01_graph_metrics", params)     # doctest: +SKIP
    >>> run.write({"f1": 0.5}, device="cpu")      # doctest: +SKIP
    """

    def __init__(self, notebook: str, params: Mapping[str, Any], variant: str | None = None):
        if variant is not None and (not isinstance(variant, str) or not variant.isidentifier()):
            raise ValueError(f"variant must be None or a name of letters, digits and underscores, got {variant!r}")
        self.notebook = notebook
        self.params = dict(params)
        self.variant = variant
        self.started = time.time()

    @property
    def name(self) -> str:
        """The results file's stem: the notebook, or ``<notebook>-<variant>`` for a run on other data
        (``03_relationship_models-vmrd``), so that it never replaces the notebook's own file."""
        return self.notebook if self.variant is None else f"{self.notebook}-{self.variant}"

    @property
    def path(self) -> Path:
        return resolve_results_dir(self.params["results_dir"]) / self.params["profile"] / f"{self.name}.json"

    def write(self, metrics: Mapping[str, Any], device: str) -> Path:
        record = {
            "notebook": self.name,
            "profile": self.params["profile"],
            "params": jsonable(self.params),
            "metrics": jsonable(metrics),
            "provenance": provenance(device, self.started),
        }
        return atomic_write_text(self.path, json.dumps(record, indent=2, allow_nan=False) + "\n")


def load_results(results_root: str | os.PathLike, profile: str) -> dict[str, dict[str, Any]]:
    """Every results file of one profile, keyed by its ``notebook`` field (the notebook's name, or
    ``<notebook>-<variant>`` for a run on other data; missing folder: empty dict)."""
    folder = resolve_results_dir(results_root) / profile
    found = {}
    for path in sorted(folder.glob("*.json")):
        record = json.loads(path.read_text(encoding="utf-8"))
        found[record["notebook"]] = record
    return found
