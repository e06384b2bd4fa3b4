"""Sharded, resumable generation of simulated data sets (used by the bin and traffic simulators).

A data set is a folder of ``shard-00000.npz``, ``shard-00001.npz``, ... each written atomically
(:func:`thesislib.results.atomic_write_npz`), and a ``manifest.json`` holding each finished
shard's size and sha256, written by the parent process as each shard is finished. One process at a
time makes a folder's shards (:func:`locked`, an ``flock`` on ``.lock``): two notebooks that need
the same data set at once (the test suite runs two) take turns, and the second finds the first's
shards recorded. A new run makes
the shards that are missing, not in the manifest, or that no longer match it (a file truncated or
changed after it was written is remade, never served); a reader checks a shard's size against the
manifest before loading it and names the shard and the way to remake it when it does not load.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import zipfile
import zlib
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Callable, Sequence

MANIFEST = "manifest.json"


def shard_path(folder, index: int) -> Path:
    return Path(folder) / f"shard-{index:05d}.npz"


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(folder) -> dict[str, dict]:
    """``{shard file name: {"bytes", "sha256"}}`` of a data set folder (empty when it has none)."""
    path = Path(folder) / MANIFEST
    try:
        return json.loads(path.read_text(encoding="utf-8"))["shards"]
    except (OSError, ValueError, KeyError):
        return {}


def _write_manifest(folder: Path, entries: dict[str, dict]) -> None:
    from .results import atomic_write_text

    atomic_write_text(folder / MANIFEST, json.dumps({"shards": dict(sorted(entries.items()))}, indent=1) + "\n")


@contextlib.contextmanager
def locked(folder):
    """Hold the folder's lock (blocking until another process releases it)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lock", "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def prepare(folder, n_items: int, per_shard: int) -> list[int]:
    """Create ``folder``, remove temporary files an interrupted run left and shards that do not
    match the manifest, and return the indices of the shards still to make for ``n_items`` items.
    Call it, and :func:`run`, holding :func:`locked`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for stale in folder.glob(".*.tmp*"):
        stale.unlink(missing_ok=True)
    manifest, todo, kept = read_manifest(folder), [], {}
    for k in range(-(-int(n_items) // per_shard)):
        path, entry = shard_path(folder, k), manifest.get(shard_path(folder, k).name)
        if path.is_file() and entry and path.stat().st_size == entry["bytes"] and _digest(path) == entry["sha256"]:
            kept[path.name] = entry
            continue
        path.unlink(missing_ok=True)  # missing, unrecorded, truncated or changed: remade
        todo.append(k)
    kept.update({name: e for name, e in manifest.items() if name not in kept and (folder / name).is_file()})
    _write_manifest(folder, kept)
    return todo


def _record(folder: Path, manifest: dict, made: str) -> None:
    path = Path(made)
    manifest[path.name] = {"bytes": path.stat().st_size, "sha256": _digest(path)}
    _write_manifest(folder, manifest)


def record_shard(path) -> None:
    """Enter a whole shard written by other means (a test's hand-made data set) in its folder's
    manifest."""
    path = Path(path)
    _record(path.parent, read_manifest(path.parent), str(path))


def run(make: Callable, jobs: Sequence, per_job: int, workers: int, desc: str, unit: str, progress: bool, *,
        folder) -> None:
    """Run ``make(job)`` (which returns the path of the shard it wrote) for every job, in
    ``workers`` forked processes, recording each finished shard in ``folder``'s manifest, with a
    tqdm bar whose long refresh interval keeps a notebook's saved output short."""
    from tqdm import tqdm

    manifest = read_manifest(folder)
    done = lambda made: _record(Path(folder), manifest, made)
    # disable=None: a bar on a terminal only, never in an executed notebook's page
    bar = tqdm(total=len(jobs) * per_job, desc=desc, unit=unit, disable=None if progress and jobs else True,
               mininterval=20)
    if workers == 1 or len(jobs) <= 1:
        for job in jobs:
            done(make(job))
            bar.update(per_job)
    else:  # each shard recorded as soon as it is finished; on an error the queued ones are dropped
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("fork")) as pool:
            pending = {pool.submit(make, job) for job in jobs}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_EXCEPTION)
                for future in finished:
                    if future.exception() is None:
                        done(future.result())
                        bar.update(per_job)
                failed = [f for f in finished if f.exception() is not None]
                if failed:
                    for future in pending:
                        future.cancel()
                    raise failed[0].exception()
    bar.close()


def checked(path, remake: str) -> Path:
    """``path`` after checking its size against its folder's manifest; ``remake`` says how to make
    it again (the function or notebook to run) in the error otherwise."""
    path = Path(path)
    entry = read_manifest(path.parent).get(path.name)
    if not path.is_file() or entry is None or path.stat().st_size != entry["bytes"]:
        raise ValueError(f"shard {path} is missing, unrecorded or damaged (its size does not match "
                         f"{path.parent / MANIFEST}); {remake} remakes it")
    return path


def load(path, remake: str, keys: Sequence[str] | None = None) -> dict:
    """The arrays of a shard (``keys``, or all), with an error naming it and the way to remake it
    when it does not load."""
    import numpy as np

    path = checked(path, remake)
    try:
        with np.load(path, allow_pickle=False) as data:
            return {key: data[key] for key in (data.files if keys is None else keys)}
    except (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError, KeyError) as error:
        raise ValueError(f"shard {path} does not load ({error}); {remake} remakes it") from error
