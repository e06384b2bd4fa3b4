"""Check environment.lock: complete, hashed, true to environment.txt and to the environment.

``environment.txt`` is the human list of direct pins; ``make lock`` resolves it into
``environment.lock``, every distribution pinned ``==`` with the sha256 of its files, which
``make setup`` installs with hashes required. :func:`check` lists what is wrong:

- an entry of the lock that is not ``name==version`` or has no ``--hash=sha256:`` line;
- a direct pin of ``environment.txt`` missing from the lock or at another version (the lock is
  older than an edit of ``environment.txt``: run ``make lock``);
- with ``installed`` (name -> version, e.g. :func:`installed` of the running environment), an
  installed distribution other than the project that the lock does not hold at its version. The
  benchmark extras (``benchmarks/requirements.txt``, which ``make bench`` installs by hand) pass
  at the version pinned there.

Standard library only: ``make setup`` runs it before anything is installed.

    python tools/check_lock.py               # the lock, environment.txt and the running environment
    python tools/check_lock.py --pins-only   # the lock and environment.txt only (make setup)
    python tools/check_lock.py --entry uv    # print one entry with its hashes (make setup's uv)
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Mapping

ROOT = Path(__file__).resolve().parent.parent
PROJECT = "thesislib"
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(\[[^\]]*\])?\s*==\s*([^\s;\\]+)")


def normal(name: str) -> str:
    """A distribution's name as the registries compare it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def parse_lock(text: str) -> tuple[dict[str, tuple[str, list[str]]], list[str]]:
    """The lock's entries, ``{name: (version, [sha256, ...])}``, and the lines that are not pins."""
    entries: dict[str, tuple[str, list[str]]] = {}
    problems, current = [], None
    for raw in text.splitlines():
        line = raw.split(" #", 1)[0].rstrip().rstrip("\\").strip() if not raw.lstrip().startswith("#") else ""
        if not line:
            continue
        if raw[:1].isspace():  # a continuation line of the entry above (its hashes)
            for part in line.split() if current is not None else ():
                if part.startswith("--hash="):
                    algorithm, _, value = part.removeprefix("--hash=").partition(":")
                    if algorithm == "sha256" and re.fullmatch(r"[0-9a-f]{64}", value):
                        entries[current][1].append(value)
            continue
        match = _PIN.match(line)
        if not match:
            problems.append(f"environment.lock: not pinned with ==: {line}")
            current = None
            continue
        current = normal(match.group(1))
        entries[current] = (match.group(3), [])
        for part in line[match.end():].split():  # hashes on the pin's own line
            if part.startswith("--hash=sha256:"):
                entries[current][1].append(part.removeprefix("--hash=sha256:"))
    return entries, problems


def parse_pins(text: str) -> dict[str, str]:
    """The ``name==version`` lines of a requirements file (comments and options left out)."""
    pins = {}
    for raw in text.splitlines():
        match = _PIN.match(raw.split("#", 1)[0].strip())
        if match:
            pins[normal(match.group(1))] = match.group(3)
    return pins


def installed() -> dict[str, str]:
    """The distributions installed in the running environment, ``{normal name: version}``."""
    from importlib import metadata

    return {normal(d.metadata["Name"]): d.version for d in metadata.distributions() if d.metadata["Name"]}


def check(lock: str | Path, requirements: str | Path | None = ROOT / "environment.txt",
          installed: Mapping[str, str] | None = None,
          extras: str | Path | None = ROOT / "benchmarks" / "requirements.txt") -> list[str]:
    """What is wrong with ``lock`` (a path), against the direct pins of ``requirements`` and,
    where given, the ``installed`` distributions (the project itself and the pins of ``extras``
    at their version left out); empty when nothing is."""
    entries, problems = parse_lock(Path(lock).read_text(encoding="utf-8"))
    if not entries:
        problems.append(f"{lock}: no pinned entry")
    problems += [f"environment.lock: {name}=={version} has no --hash=sha256: line"
                 for name, (version, hashes) in sorted(entries.items()) if not hashes]
    if requirements is not None:
        for name, version in sorted(parse_pins(Path(requirements).read_text(encoding="utf-8")).items()):
            if name not in entries:
                problems.append(f"{name}=={version} of environment.txt is not in environment.lock (run make lock)")
            elif entries[name][0] != version:
                problems.append(f"{name}=={version} of environment.txt is {name}=={entries[name][0]} in "
                                f"environment.lock (run make lock)")
    if installed is not None:
        allowed = parse_pins(Path(extras).read_text(encoding="utf-8")) if extras and Path(extras).is_file() else {}
        for name, version in sorted((normal(n), v) for n, v in installed.items()):
            if name == PROJECT or allowed.get(name) == version:
                continue
            if name not in entries:
                problems.append(f"{name}=={version} is installed but not in environment.lock")
            elif entries[name][0] != version:
                problems.append(f"{name}=={version} is installed but environment.lock pins {name}=={entries[name][0]}")
    return problems


def entry(lock: str | Path, name: str) -> str:
    """One entry of the lock as a requirements line with its hashes (``pip install --require-hashes``)."""
    version, hashes = parse_lock(Path(lock).read_text(encoding="utf-8"))[0][normal(name)]
    return " ".join([f"{name}=={version}", *(f"--hash=sha256:{h}" for h in hashes)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--lock", default=str(ROOT / "environment.lock"))
    parser.add_argument("--requirements", default=str(ROOT / "environment.txt"))
    parser.add_argument("--pins-only", action="store_true", help="leave the running environment out")
    parser.add_argument("--entry", metavar="NAME", help="print the lock's entry for NAME with its hashes")
    args = parser.parse_args(argv)
    if args.entry:
        print(entry(args.lock, args.entry))
        return 0
    problems = check(args.lock, args.requirements, None if args.pins_only else installed())
    for problem in problems:
        print(problem, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
