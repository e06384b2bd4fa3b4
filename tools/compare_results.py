"""Which numbers of two results folders differ, notebook by notebook (timings, paths and keys left out).

    .venv/bin/python tools/compare_results.py results/smoke /tmp/other/results/smoke

For checking that a change moved no number (a refactor, a move of files), or how far two machines'
builds differ. Every leaf of each file's ``metrics`` is compared; floats equal to 1e-9 relative.
Exit status 1 when any number differs.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

# leaves whose path names a timing, a cache or a place: they differ between any two runs
SKIPPED = ("second", "elapsed", "time", "_ms", "per_s", "started", "summary", "cost", "wall", "cache", "key",
           "folder", "path")


def leaves(value, prefix: str = ""):
    """``(path, value)`` of every leaf of a JSON value."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{prefix}/{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, value


def _equal(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def differences(a: dict, b: dict) -> tuple[int, list[str]]:
    """How many leaves of two metrics dicts were compared, and the paths of those that differ."""
    x, y = dict(leaves(a)), dict(leaves(b))
    compared = sorted(k for k in x.keys() | y.keys() if not any(s in k.lower() for s in SKIPPED))
    return len(compared), [k for k in compared if k not in x or k not in y or not _equal(x[k], y[k])]


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2].strip())
        return 2
    first, second = (Path(a) for a in args)
    differ = False
    for path in sorted(first.glob("*.json")):
        other = second / path.name
        if not other.is_file():
            print(f"{path.name}: not in {second}")
            continue
        n, diff = differences(json.loads(path.read_text())["metrics"], json.loads(other.read_text())["metrics"])
        differ |= bool(diff)
        print(f"{path.name}: {n} numbers compared, {len(diff)} differ" + "".join(f"\n  {d}" for d in diff[:8]))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
