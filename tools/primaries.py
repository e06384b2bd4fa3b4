"""Every primary comparison of a build, one line each: what the comparison page shows claim by claim,
as one Markdown table (for a closing note, a review, or a diff between two builds).

    python tools/primaries.py [PROFILE]      # default: book; reads results/<PROFILE>/ and results/full/

Each line: the claim, its notebook, the reading (``build``: this profile's results files; ``full``:
the committed confirmatory run, where there is one), the effect and its interval, the runs per arm,
δ, the verdict, the power at δ (:func:`thesislib.stats.power_at_delta`) and the runs per arm that
would bring the half-width below δ/2 (:func:`thesislib.stats.runs_to_decide`). A revised claim is
marked post hoc with the commit of its declaration.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROFILES = ("smoke", "book", "full")


def _num(x) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and math.isinf(x):
        return "+∞" if x > 0 else "−∞"
    return f"{x:+.3f}"


def _runs_to_decide(runs) -> str:
    if runs is None:
        return "cannot be said"
    if isinstance(runs, float) and math.isinf(runs):
        return "none: only more test items"
    return "10 000 or more" if runs >= 10_000 else str(runs)


def lines(profile: str = "book", root: Path = ROOT) -> list[str]:
    """The table's lines for the results files of ``profile`` under ``root/results``."""
    from thesislib.claims import comparison_rows
    from thesislib.results import build_results, load_results
    from thesislib.stats import power_at_delta, runs_to_decide

    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}; got {profile!r}")
    _, current = build_results(root / "results", profile)
    full = load_results(root / "results", "full")
    out = ["| claim | notebook | reading | effect [95 % interval] | runs per arm | δ | verdict | power at δ | runs to decide |",
           "|---|---|---|---|---|---|---|---|---|"]
    for row in comparison_rows(current, full):
        for which, c in (("build", row["primary"]), ("full", row["primary_full"])):
            if c is None or isinstance(c, str):
                continue
            power = power_at_delta(c)
            runs = c.n if isinstance(c.n, int) else f"{c.n[0]} and {c.n[1]}"
            unit = f" {row['unit']}" if row.get("unit") else ""
            key = row["key"] + (f" (post hoc, declared at {row['post_hoc']})" if row.get("post_hoc") else "")
            reading = {"build": "full (this build, unpublished)" if profile == "full" else profile,
                       "full": "full (committed)"}[which]
            out.append(f"| {key} | {row['notebook']} | {reading} | "
                       f"{_num(c.effect)} [{_num(c.low)}, {_num(c.high)}]{unit} | {runs} | "
                       f"{'—' if c.smallest_effect is None else f'{c.smallest_effect:.3g}'} | {c.verdict} | "
                       f"{'—' if power is None else f'{power:.2f}'} | {_runs_to_decide(runs_to_decide(c))} |")
    return out


if __name__ == "__main__":
    if len(sys.argv) > 2:
        raise SystemExit(__doc__)
    try:
        print("\n".join(lines(sys.argv[1] if len(sys.argv) == 2 else "book")))
    except ValueError as error:
        raise SystemExit(str(error))
