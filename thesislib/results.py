"""Results files of the notebooks, written atomically with their provenance.

Each notebook ends by writing ``<results_dir>/<profile>/<notebook>.json`` holding the resolved
parameters, the chapter's metrics and where they came from (git revision, package versions,
device, timings, a content hash of every thesislib module the run had imported). The book's
thesis-vs-reproduction page is built from these files.

Results cannot overwrite what they are not: a run whose parameters differ from its profile's
defaults is a *custom* run and goes to ``<results_dir>/custom/<hash of its parameters>/``; a run
at the ``full`` profile goes to ``<results_dir>/unpublished/full/`` unless it is published
(``make publish-full NB=...``, which refuses a tree with uncommitted changes and sets
``THESISLIB_PUBLISH=1``; the run itself checks again that it started from a clean tree at a known
commit and that no module changed while it ran), so only an explicit step replaces a committed full
result. The git revision and the code hashes are taken when the run starts.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import subprocess
import sys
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


def from_repo_root(path: str | os.PathLike) -> Path:
    """``path`` (a results or data folder) as an absolute path: a relative one is taken from the
    repository root, so a notebook writes to the same place whether it runs from ``notebooks/``
    (an executed copy under ``.executed/<profile>/notebooks/``, which tools/execute_notebooks.py runs
    in its own folder) or from the root (``make rerun``)."""
    path = Path(path)
    return path if path.is_absolute() else repo_root() / path


def resolve_results_dir(results_dir: str | os.PathLike) -> Path:
    """Deprecated name of :func:`from_repo_root` (it is used on data folders too); goes in the next release."""
    import warnings

    warnings.warn("resolve_results_dir is now from_repo_root", DeprecationWarning, stacklevel=2)
    return from_repo_root(results_dir)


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


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to a temporary file beside ``path``, flush it to disk, make it readable by all
    (``mkstemp`` makes 0600 files) and rename it into place: a reader sees the old file or the
    whole new one, never a part. The one atomic write of the package."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """:func:`atomic_write_bytes` of ``text`` in UTF-8."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_npz(path: str | os.PathLike, arrays: dict) -> Path:
    """``np.savez_compressed`` of ``arrays``, written by :func:`atomic_write_bytes`."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return atomic_write_bytes(path, buffer.getvalue())


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=repo_root(), capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


PUBLISH_ENV = "THESISLIB_PUBLISH"
# parameters that say where or on what a run happens, not what it computes (a run on other data is
# named by its variant instead)
_NOT_CUSTOM = ("profile", "results_dir", "device", "data_dir", "data_source", "data_root", "workers", "executor",
               "executor_folder", "slurm_partition", "slurm_gpus_per_job", "slurm_cpus_per_job", "slurm_minutes")


def _file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def code_hashes() -> dict[str, str]:
    """Content hashes of the thesislib modules imported so far, by path from the repository root:
    the code that made a result (the infrastructure of :data:`thesislib.codehash.INFRASTRUCTURE`
    left out)."""
    from .codehash import INFRASTRUCTURE

    root, out = repo_root(), {}
    for name, module in sorted(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if (name == "thesislib" or name.startswith("thesislib.")) and path and path.endswith(".py"):
            path = Path(path).resolve()
            try:
                key = path.relative_to(root).as_posix()
            except ValueError:  # an installed copy outside the repository
                key = f"{name.replace('.', '/')}{'/__init__' if path.name == '__init__.py' else ''}.py"
            if key not in INFRASTRUCTURE:
                out[key] = _file_hash(path)
    return out


def _notebook_file(name: str, root: Path) -> Path:
    return root / "notebooks" / f"{str(name).split('-')[0]}.ipynb"


def _notebook_hash(name: str, root: Path) -> str | None:
    from .codehash import notebook_code_hash

    path = _notebook_file(name, root)
    try:
        return notebook_code_hash(path) if path.is_file() else None
    except (OSError, ValueError, KeyError):
        return None


def used_code(notebook: str, root: str | os.PathLike | None = None) -> set[str] | None:
    """The thesislib modules that notebook ``notebook``'s results depend on (paths from the
    repository root): those its code cells import, followed into the functions they call (the
    rule of the jobs' cache keys, :func:`thesislib.codehash.source_files`). A results file also
    records the modules that were merely loaded beside them (the chapter registry loads every
    topic's chapter object and package); an edit there changed nothing the notebook computed.
    ``None`` when the notebook's file, or a module it imports, is not there."""
    from .codehash import notebook_sources, source_files

    root = Path(root) if root is not None else repo_root()
    path = _notebook_file(notebook, root)
    try:
        modules = {".".join(p.relative_to(root).with_suffix("").parts).removesuffix(".__init__")
                   for p in notebook_sources(path, root)} if path.is_file() else None
        return None if modules is None else \
            {p.relative_to(root).as_posix() for m in modules for p in source_files(m, root, calls=True)}
    except (OSError, ValueError):  # a module gone: the notebook no longer runs as it did
        return None


def changed_code(record: Mapping[str, Any], root: str | os.PathLike | None = None) -> list[str] | None:
    """The code that has changed since ``record`` was written: the thesislib modules whose content
    hash no longer matches (or that are gone), among those its notebook uses (:func:`used_code`,
    where the notebook is there), and its notebook when its code cells changed. For a record
    written before hashes were kept, the files that differ from its git revision (``git diff``)
    among those its notebook imports today, and the notebook. ``None`` when neither can tell."""
    root = Path(root) if root is not None else repo_root()
    prov = record.get("provenance") or {}
    name = record.get("notebook", "")
    code = prov.get("code")
    if code is not None:
        used = used_code(name, root) if name else None
        changed = [p for p, h in code.items() if (used is None or p in used or not (root / p).is_file())
                   and (not (root / p).is_file() or _file_hash(root / p) != h)]
        if prov.get("notebook_code") is not None and _notebook_hash(name, root) != prov["notebook_code"]:
            changed.append(_notebook_file(name, root).relative_to(root).as_posix())
        return sorted(changed)
    rev = prov.get("git_rev")
    if not rev or rev == "unknown":
        return None
    notebook = _notebook_file(name, root)
    try:
        out = subprocess.run(["git", "diff", "--relative", "--name-only", rev, "--", "thesislib", "notebooks"],
                             cwd=root, capture_output=True, text=True, timeout=20, check=True)
        changed = {line for line in out.stdout.splitlines() if line.endswith(".py")}
        wanted = set()
        if notebook.is_file():  # only what the notebook imports today
            from .codehash import INFRASTRUCTURE, notebook_sources

            wanted = {p.relative_to(root).as_posix() for p in notebook_sources(notebook, root)} - set(INFRASTRUCTURE)
        changed &= wanted
        if notebook.relative_to(root).as_posix() in out.stdout.splitlines():
            changed.add(notebook.relative_to(root).as_posix())
    except (OSError, subprocess.SubprocessError, ValueError, KeyError):
        return None
    return sorted(changed)


def custom_changes(notebook: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters of a run that differ from its profile's defaults (``seed`` from the profile's
    block, :data:`thesislib.profiles.SEED_BLOCKS`), as ``{name: value}``; empty for a run of the
    profile itself. ``workers`` never makes a run custom. A thread count whose value changes the
    numbers (``detector_threads``: a detector's float32 sums) is custom unless it is the profile's
    own count (:class:`~thesislib.machine.Threads`' ``most``): a machine with fewer cores, or a run
    given fewer ``workers``, trains another detector, and its results file goes to
    ``results/custom/``."""
    from .profiles import chapters, seed_block

    from .machine import Threads

    base = notebook.split("-")[0]
    where = {k: v for k, v in params.items() if k in _NOT_CUSTOM}  # workers among them
    table = chapters()[base].defaults(params["profile"], given=where) if base in chapters() else {}
    if base in chapters():  # threads whose count changes the numbers: custom below the profile's own count
        for name, p in chapters()[base].params.items():
            rule = getattr(p, params["profile"])
            if isinstance(rule, Threads) and name in table:
                table[name] = rule.most
    defaults = {"seed": seed_block(params["profile"]), **table}
    return {k: v for k, v in params.items() if k not in _NOT_CUSTOM and k in defaults and v != defaults[k]}


def params_key(params: Mapping[str, Any]) -> str:
    """12 hex digits of the hash of a run's parameters (those that change what it computes)."""
    text = json.dumps({k: v for k, v in jsonable(params).items() if k not in _NOT_CUSTOM}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


# environment variables that limit the instruction sets of torch's, MKL's and oneDNN's CPU kernels;
# float32 sums in another order under another set, so a run records the ones it had
ISA_LIMITS = ("ATEN_CPU_CAPABILITY", "MKL_CBWR", "MKL_ENABLE_INSTRUCTIONS", "ONEDNN_MAX_CPU_ISA")


def kernels_isa(load: bool = False) -> dict[str, Any]:
    """The instruction set of the CPU kernels: torch's (``torch.backends.cpu.get_cpu_capability()``,
    ``"kernels"``; torch is imported for it only with ``load``, else read where it is loaded already,
    ``None`` otherwise) and the limits set on torch's, MKL's and oneDNN's (:data:`ISA_LIMITS`)."""
    torch = sys.modules.get("torch")
    if torch is None and load:
        try:
            import torch
        except ImportError:
            torch = None
    return {"kernels": None if torch is None else torch.backends.cpu.get_cpu_capability(),
            "limits": {name: os.environ[name] for name in ISA_LIMITS if name in os.environ}}


def cpu_record() -> dict[str, Any]:
    """The CPU that computed a result: its model, its cores, the instruction set torch's kernels
    use (when torch is loaded) and any limits set on it (:func:`kernels_isa`)."""
    model = None
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            model = next((line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")), None)
    except OSError:
        pass
    isa = kernels_isa()
    record = {"model": model, "cores": os.cpu_count(), "limits": isa["limits"]}
    if isa["kernels"] is not None:
        record["kernels"] = isa["kernels"]
    return record


def provenance(device: str, started: float) -> dict[str, Any]:
    """Where a result came from: git revision and dirty flag, versions, device, the CPU and its
    kernels' instruction set, timings and the content hashes of the thesislib modules in use."""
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
        "cpu": cpu_record(),
        "started": datetime.fromtimestamp(started, timezone.utc).isoformat(timespec="seconds"),
        "elapsed_s": round(time.time() - started, 3),
        "code": code_hashes(),
    }


class _Traced(dict):
    """A stored comparison that notes its path in ``read`` when its verdict is read."""

    def __init__(self, value, path, read):
        super().__init__(value)
        self.path, self.read = path, read

    def __getitem__(self, key):
        if key == "verdict":
            self.read.append(self.path)
        return super().__getitem__(key)

    def get(self, key, default=None):
        return self[key] if key in self else default


def _traced(value: Any, read: list, path: tuple = ()):
    """A copy of ``value`` whose comparisons (dicts with an effect, an interval and a verdict) are
    :class:`_Traced`."""
    if isinstance(value, dict):
        copy = {k: _traced(v, read, path + (k,)) for k, v in value.items()}
        return _Traced(copy, path, read) if {"effect", "low", "high", "verdict"} <= value.keys() else copy
    if isinstance(value, list):
        return [_traced(v, read, path + (i,)) for i, v in enumerate(value)]
    return value


def mark_primary(stored: dict[str, Any], chapter, name: str) -> list[tuple[str, tuple]]:
    """Mark, in the JSON-ready metrics ``stored`` of results file ``name``, each claim's primary
    comparison: ``"primary": true`` and ``"claim": <key>`` in the stored comparison that the claim
    reads (found by tracing which one its reader opens, so that two equal comparisons are never
    confused), or under ``stored["primary"][<key>]`` when the claim derives it rather than reads it.
    Returns the (claim, path) pairs marked; a claim whose numbers are not in ``stored`` is left out."""
    marked = []
    for claim in chapter.claims:
        if claim.primary is None or claim.notebook != name:
            continue
        read: list = []
        try:
            target = jsonable(claim.primary(chapter.view(_traced(stored, read))).as_dict())
        except (KeyError, TypeError, IndexError, AttributeError):  # a run that does not hold this claim's arms
            continue
        paths = []
        for path in dict.fromkeys(read):
            node = stored
            for key in path:
                node = node[key]
            if all(node.get(k) == v for k, v in target.items()):
                paths.append(path)
        if len(paths) != 1:  # derived from the stored numbers, not one of them
            stored.setdefault("primary", {})[claim.key] = dict(target)
            paths = [("primary", claim.key)]
        node = stored
        for key in paths[0]:
            node = node[key]
        node.update(primary=True, claim=claim.key)
        marked.append((claim.key, paths[0]))
    return marked


class Run:
    """A notebook's run: created right after its parameters are resolved, closed by :meth:`write`.

    >>> run = Run("01_graph_metrics", params)     # doctest: +SKIP
    >>> run.write({"f1": 0.5}, device="cpu")      # doctest: +SKIP
    """

    def __init__(self, notebook: str, params: Mapping[str, Any], variant: str | None = None,
                 implied: tuple[str, ...] = ()):
        if variant is not None and (not isinstance(variant, str) or not variant.isidentifier()):
            raise ValueError(f"variant must be None or a name of letters, digits and underscores, got {variant!r}")
        self.notebook = notebook
        self.params = dict(params)
        self.variant = variant
        self.implied = tuple(implied)  # parameters the variant sets (not a choice of the user's)
        self.started = time.time()
        # the code as the run starts (the notebooks make their Run after their imports): what ran
        status = _git("status", "--porcelain", "--", ".", ":(exclude)results")
        self._start = {"git_rev": _git("rev-parse", "HEAD") or "unknown",
                       "git_dirty": None if status is None else bool(status), "code": code_hashes(),
                       "notebook_code": _notebook_hash(self.name, repo_root())}

    @property
    def name(self) -> str:
        """The results file's stem: the notebook, or ``<notebook>-<variant>`` for a run on other data
        (``03_relationship_models-vmrd``), so that it never replaces the notebook's own file."""
        return self.notebook if self.variant is None else f"{self.notebook}-{self.variant}"

    @property
    def custom(self) -> dict[str, Any]:
        """The parameters that make this a custom run (empty for a run of its profile)."""
        return {k: v for k, v in custom_changes(self.notebook, self.params).items() if k not in self.implied}

    @property
    def path(self) -> Path:
        """``<results_dir>/<profile>/<name>.json`` for a run of its profile;
        ``<results_dir>/custom/<params_key>/<profile>/<name>.json`` for a custom run;
        ``<results_dir>/unpublished/full/<name>.json`` for a ``full`` run not being published."""
        root, profile = from_repo_root(self.params["results_dir"]), self.params["profile"]
        if self.custom:
            return root / "custom" / params_key(self.params) / profile / f"{self.name}.json"
        if profile == "full" and not self.publishable:
            return root / "unpublished" / profile / f"{self.name}.json"
        return root / profile / f"{self.name}.json"

    @property
    def publishable(self) -> bool:
        """A full run is published only through ``make publish-full`` (``THESISLIB_PUBLISH=1``),
        from a clean tree at a known commit, with no thesislib module changed while it ran."""
        if os.environ.get(PUBLISH_ENV) != "1":
            return False
        now = code_hashes()
        unchanged = all(now.get(p) == h for p, h in self._start["code"].items())
        return self._start["git_dirty"] is False and self._start["git_rev"] != "unknown" and unchanged

    @property
    def shown(self) -> str:
        """Where the results file goes, from the repository root when it lies inside it."""
        try:
            return self.path.relative_to(repo_root()).as_posix()
        except ValueError:
            return str(self.path)

    def write(self, metrics: Mapping[str, Any], device: str) -> Path:
        """Write the results file atomically. ``device`` is where the work ran; a notebook whose
        chapter is ``cpu_only`` records ``cpu`` whatever device it was given."""
        from .profiles import chapters

        base = chapters().get(self.notebook.split("-")[0])
        prov = provenance("cpu" if base is not None and base.cpu_only else device, self.started)
        now = prov["code"]
        prov.update(git_rev=self._start["git_rev"], git_dirty=self._start["git_dirty"],
                    code={**now, **self._start["code"]}, notebook_code=self._start["notebook_code"])
        moved = sorted(p for p, h in self._start["code"].items() if now.get(p) != h)
        if moved:  # edited while the run went on: the hashes are the run's, and the file says so
            prov["changed_during_run"] = moved
        from .machine import record as machine_record

        # the cores and memory it had, and the workers (and detector_threads) it used, which change no result
        prov["machine"] = machine_record(self.params)
        stored = jsonable(metrics)
        if base is not None:
            mark_primary(stored, base, self.name)
        record = {
            "notebook": self.name,
            "profile": self.params["profile"],
            "params": jsonable(self.params),
            "custom": jsonable(self.custom),
            "metrics": stored,
            "provenance": prov,
        }
        return atomic_write_text(self.path, json.dumps(record, indent=2, allow_nan=False) + "\n")


def build_results(results_root: str | os.PathLike, profile: str) -> tuple[Path, dict[str, dict[str, Any]]]:
    """The folder and the results files that a build at ``profile`` wrote: ``results/<profile>/``,
    except at ``full``, whose runs stay under ``results/unpublished/full/`` until ``make
    publish-full`` (the committed ``results/full/`` is shown beside them). The one rule of every
    page that reads "this build"."""
    base = Path(results_root) / "unpublished" if profile == "full" else Path(results_root)
    return base / profile, load_results(base, profile)


def load_results(results_root: str | os.PathLike, profile: str) -> dict[str, dict[str, Any]]:
    """Every results file of one profile, keyed by its ``notebook`` field (the notebook's name, or
    ``<notebook>-<variant>`` for a run on other data; missing folder: empty dict)."""
    folder = from_repo_root(results_root) / profile
    found = {}
    for path in sorted(folder.glob("*.json")):
        record = json.loads(path.read_text(encoding="utf-8"))
        found[record["notebook"]] = record
    return found
