"""Execute the book's notebooks into an executed tree: the one way every build executes them.

Every build executes the committed notebooks here, with papermill (no parameters injected: the
profile is ``THESISLIB_PROFILE``, which :func:`execute` sets for the kernel), each in the folder of
its executed copy, and Jupyter Book then renders the executed tree with execution off
(``tools/stage_book.py``, which refuses a copy that is not current). ``make book`` runs them one
after the other in the order of ``_toc.yml`` (the command below); ``make test`` and ``make
book-smoke`` call :func:`execute` from ``tests/test_execute_notebooks.py``, two at a time at
``smoke``, where numbers are not meaningful. Usage::

    python tools/execute_notebooks.py --profile book --out .executed/book [--force] [NAME ...]

An executed copy ``<out>/notebooks/<name>.ipynb`` records in its metadata (``thesislib.execution``)
the key it was made under and the sha256 of every results file its run wrote (its files under
``results/``, compared before and after the run). It is served again, not re-executed, only while both still
hold: the key is the committed notebook's bytes, every file of ``thesislib``, this tool, the profile,
the threads' environment variables and the environment (the lock's hash and the CPU kernels'
instruction set, :func:`thesislib.environment.environment_key`). A run that wrote no results file
is never current. ``--force`` executes every named notebook whatever it finds. A copy is written to
a temporary name and renamed into place, so an interrupted run leaves no half copy; a failed run
leaves any older copy in place, which is not current, so no build renders it (stage_book.py
refuses it); its error names the notebook and holds the failing cell's traceback.

Each notebook prints one line, ``executed <name> at <profile> in <s> s`` or ``current <name> at
<profile>: served, key <key>``, which is how a build's log shows that each notebook ran once
(``make test`` prints the same lines at its end, from the copies' stamps).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAMP = "thesislib"  # the executed copy's metadata entry: {"execution": {...}}
PROFILES = ("smoke", "book", "full")
TIMEOUT_S = {"smoke": 600, "book": 3600, "full": None}  # per cell
THREADS_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")  # the kernel inherits them; torch's sums follow them


def toc_notebooks(root: Path = ROOT) -> list[str]:
    """The notebooks' names in the order ``_toc.yml`` lists them (the book's reading order, in
    which a notebook comes after those whose jobs it reads: 09 after 03), then any other notebook of
    ``notebooks/`` in name order."""
    import yaml

    found: list[str] = []

    def walk(entry):
        if isinstance(entry, dict):
            name = entry.get("file", "")
            if name.startswith("notebooks/"):
                found.append(name.removeprefix("notebooks/"))
            for value in entry.values():
                walk(value)
        elif isinstance(entry, list):
            for item in entry:
                walk(item)

    toc = root / "_toc.yml"
    if toc.is_file():
        walk(yaml.safe_load(toc.read_text(encoding="utf-8")))
    rest = sorted(p.stem for p in (root / "notebooks").glob("*.ipynb") if p.stem not in found)
    return [name for name in found if (root / "notebooks" / f"{name}.ipynb").is_file()] + rest


def execution_key(name: str, profile: str, root: Path = ROOT, environment: str | None = None) -> str:
    """16 hex digits of what an executed copy of notebook ``name`` is made from: the committed
    notebook's bytes, every file of ``thesislib``, this tool's source, the profile, the threads'
    variables (:data:`THREADS_ENV`) and the environment key
    (:func:`thesislib.environment.environment_key`, computed here unless given)."""
    from thesislib.codehash import tree_hash

    if environment is None:
        from thesislib.environment import environment_key

        environment = environment_key(root)
    source = hashlib.sha256((root / "notebooks" / f"{name}.ipynb").read_bytes()).hexdigest()
    tool = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
    threads = ",".join(f"{v}={os.environ.get(v, '')}" for v in THREADS_ENV)
    return tree_hash(root, f"notebook={name}:{source}\ntool={tool}\nprofile={profile}\nthreads={threads}\n"
                           f"environment={environment}")


def _sha256(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def _results_state(root: Path, name: str) -> dict[str, tuple[int, int]]:
    """Every results file of notebook ``name`` under ``root/results`` (``<name>.json``, or
    ``<name>-<variant>.json`` for a run on other data, in any profile's or custom run's folder) with
    its modification time and size."""
    found = {}
    for path in (root / "results").rglob(f"{name}*.json"):
        stat = path.stat()
        found[str(path.relative_to(root))] = (stat.st_mtime_ns, stat.st_size)
    return found


def stamp_of(path: Path) -> dict | None:
    """The ``thesislib.execution`` entry of an executed copy (``None``: no copy, or one not made here)."""
    try:
        notebook = json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    return notebook.get("metadata", {}).get(STAMP, {}).get("execution")


def is_current(name: str, profile: str, key: str, out: Path, root: Path = ROOT) -> bool:
    """Whether ``out``'s copy of ``name`` was made under ``key`` and every results file its run
    wrote is still the one it wrote (one removed or rewritten since, by another run, makes it
    stale; a run that wrote none is never current)."""
    stamp = stamp_of(out / "notebooks" / f"{name}.ipynb")
    if stamp is None or stamp.get("key") != key or stamp.get("profile") != profile:
        return False
    written = stamp.get("results") or {}
    return bool(written) and all(_sha256(root / path) == digest for path, digest in written.items())


def stale_copies(out: Path, profile: str, root: Path = ROOT, environment: str | None = None) -> list[str]:
    """The notebooks whose copy under ``out`` a build at ``profile`` must not render: missing, or
    not current (:func:`is_current`), with the reason."""
    if environment is None:
        from thesislib.environment import environment_key

        environment = environment_key(root)
    problems = []
    for name in toc_notebooks(root):
        copy = out / "notebooks" / f"{name}.ipynb"
        if not copy.is_file():
            problems.append(f"{name} (no executed copy)")
        elif not is_current(name, profile, execution_key(name, profile, root, environment), out, root):
            problems.append(f"{name} (made under another notebook, code, profile or environment, or its results file changed since)")
    return problems


def execute(name: str, profile: str, out: Path, root: Path = ROOT, force: bool = False,
            environment: str | None = None) -> tuple[str, float]:
    """Execute notebook ``name`` at ``profile`` into ``out/notebooks/`` unless its copy is current
    (:func:`is_current`); returns ``("executed" | "current", seconds)``. A failure raises
    ``RuntimeError`` naming the notebook, with the failing cell's traceback; so does a run that
    wrote no results file."""
    import nbformat
    import papermill

    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}; got {profile!r}")
    source = root / "notebooks" / f"{name}.ipynb"
    if not source.is_file():
        known = ", ".join(toc_notebooks(root))
        raise ValueError(f"notebook must be one of {known}; got {name!r}")
    key = execution_key(name, profile, root, environment)
    folder = out / "notebooks"
    target = folder / f"{name}.ipynb"
    if not force and is_current(name, profile, key, out, root):
        return "current", 0.0
    folder.mkdir(parents=True, exist_ok=True)
    partial = folder / f".{name}.{os.getpid()}.partial.ipynb"
    before = _results_state(root, name)
    previous = os.environ.get("THESISLIB_PROFILE")
    os.environ["THESISLIB_PROFILE"] = profile  # the kernel inherits it: the notebook's profile
    started = time.perf_counter()
    try:  # no output path: papermill would write the whole notebook twice per cell; it is written once, below
        notebook = papermill.execute_notebook(str(source), None, parameters=None, cwd=str(folder),
                                              progress_bar=False, log_output=False, kernel_name="python3",
                                              execution_timeout=TIMEOUT_S[profile])
    except Exception as error:  # papermill's execution error (with the cell's traceback), a timeout, a dead kernel
        raise RuntimeError(f"notebook {name} failed at {profile}: {type(error).__name__}: "
                           f"{str(error).strip()[-3000:]}") from error
    finally:
        if previous is None:
            os.environ.pop("THESISLIB_PROFILE", None)
        else:
            os.environ["THESISLIB_PROFILE"] = previous
    elapsed = time.perf_counter() - started
    after = _results_state(root, name)
    written = {path: _sha256(root / path) for path, state in sorted(after.items()) if before.get(path) != state}
    if not written:
        raise RuntimeError(f"notebook {name} ran at {profile} but wrote no results file {name}*.json under {root / 'results'}")
    notebook.metadata.pop("papermill", None)  # its paths and times, which the book need not carry
    notebook.metadata[STAMP] = {"execution": {"key": key, "profile": profile, "elapsed_s": round(elapsed, 1),
                                              "results": written}}
    nbformat.write(notebook, partial)
    os.replace(partial, target)
    return "executed", elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", required=True, choices=PROFILES, help="the run profile of every notebook")
    parser.add_argument("--out", required=True, type=Path, help="the executed tree (its notebooks/ folder)")
    parser.add_argument("--force", action="store_true", help="execute even a copy that is current")
    parser.add_argument("names", nargs="*", help="notebooks to execute (default: every one, in _toc.yml's order)")
    args = parser.parse_args(argv)
    names = args.names or toc_notebooks()
    unknown = sorted(set(names) - set(toc_notebooks()))
    if unknown:
        parser.error(f"names must be notebooks of notebooks/ ({', '.join(toc_notebooks())}); got {', '.join(unknown)}")
    from thesislib.environment import environment_key

    environment = environment_key(ROOT)  # the kernels' limits: the ISA variables that make sets
    for name in names:
        try:
            what, seconds = execute(name, args.profile, args.out.resolve(), force=args.force, environment=environment)
        except RuntimeError as error:
            print(error, file=sys.stderr)
            return 1
        if what == "executed":
            print(f"executed {name} at {args.profile} in {seconds:.0f} s", flush=True)
        else:
            print(f"current {name} at {args.profile}: served, key {execution_key(name, args.profile, environment=environment)}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
