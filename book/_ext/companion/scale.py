"""What scale would decide (directive ``scale-to-decide``, option ``:chapter:`` or
``:notebooks:``): each comparative claim's runs per arm, half-width, δ and the runs per arm that
would bring the half-width below δ/2."""

from __future__ import annotations

import math
import re

from docutils import nodes
from docutils.parsers.rst import Directive

from .rows import _delta, _fewest_runs, _load_rows, _runs, _size, _with_unit
from .tables import _table


def _decide_cell(row, c, per_arm: bool = False) -> str:
    """Runs per arm at which the half-width of ``c`` would fall below δ/2 (the row's
    ``runs_to_decide`` where ``c`` is the comparison that gives its verdict, from which the row
    computed it; else computed here), or why that cannot be said; ``per_arm``: the number followed
    by "runs per arm"."""
    from thesislib.stats import runs_to_decide

    if _fewest_runs(c) < 2:
        return "cannot be said: one run"
    if not (math.isfinite(c.low) and math.isfinite(c.high)):
        return "cannot be said: unbounded"
    delta = _delta(row)
    if delta is None:
        return "cannot be said: no δ"
    decisive = row.get("primary_full") if row.get("primary_full") is not None else row.get("primary")
    runs = row.get("runs_to_decide") if c is decisive else None
    if runs is None:
        runs = runs_to_decide(c, delta)
    if runs is None:
        return "cannot be said"
    if math.isinf(runs):  # thesislib.stats.NEVER: the test items' part alone keeps the half-width above δ/2
        return "no number of runs: only more test items"
    unit = " runs per arm" if per_arm else ""
    if runs >= 10_000:
        return f"10 000 or more{unit}"
    return f"{runs}{unit} (this scale suffices)" if runs <= _fewest_runs(c) else f"{runs}{unit}"


def scale_rows(rows) -> list[list[str]]:
    """One line per row with a primary comparison, the one that gives its verdict (the committed
    full run's where there is one, marked "full"; else this build's): the claim, its runs per arm,
    the half-width of its interval, δ, and the runs per arm that would bring the half-width below δ/2
    (the row's ``runs_to_decide``, which is computed from that same comparison)."""
    out = []
    for row in rows:
        c = row.get("primary_full") or row.get("primary")
        if c is None:
            continue
        unit = row.get("unit")
        half = (c.high - c.low) / 2
        runs = _runs(c) + (" (full)" if row.get("primary_full") is not None else "")
        out.append([f"{row.get('key', '')} ({row.get('where', '')})", runs,
                    _with_unit(_size(half), unit) if math.isfinite(half) else "unbounded",
                    _with_unit(_size(_delta(row)), unit) if _delta(row) is not None else "—", _decide_cell(row, c)])
    return out


def _chapter_of(text: str) -> str:
    text = text.strip()
    return text if text.lower().startswith("chapter") else f"Chapter {text}"


class ScaleToDecide(Directive):
    """For each comparative claim of a chapter (``:chapter: 3``) or of some notebooks
    (``:notebooks: 06_vehicle_distances, 07_spherical_distances``): the runs per arm of this
    build, the half-width of the primary interval, δ and :func:`thesislib.stats.runs_to_decide`."""

    has_content = False
    option_spec = {"chapter": _chapter_of, "notebooks": lambda text: [n for n in re.split(r"[,\s]+", text) if n]}

    def run(self):
        chapter, notebooks = self.options.get("chapter"), self.options.get("notebooks")
        if (chapter is None) == (notebooks is None):
            raise self.error("give exactly one of :chapter: and :notebooks:")
        rows, profile, _, _ = _load_rows(self.state.document.settings.env)
        rows = [r for r in rows if (r.get("chapter") == chapter if chapter else r.get("notebook") in notebooks)]
        scope = chapter or ", ".join(notebooks)
        lines = scale_rows(rows)
        if not lines:
            return [nodes.paragraph(text=f"No comparative claim of {scope} has results in this build "
                                         f"(the {profile} profile).")]
        note = nodes.paragraph(text=(
            f"Each comparative claim of {scope}, from the comparison that gives its verdict (the committed "
            f"full run's, marked, where there is one; else this build's at the {profile} profile): the runs "
            "per arm, the half-width of its primary interval, δ, and the runs per arm at which the half-width would "
            "fall below δ/2 (where every outcome gets a verdict) if the spread seen here held and the interval narrowed as t/√n "
            "(thesislib.stats.runs_to_decide: the run part and the run × item part of the variance shrink with the runs, "
            "the test items' part does not, so where the items' part alone keeps the half-width above δ/2 it says that no "
            "number of runs decides, and only more "
            "test items would decide)."))
        header = ["claim", "runs per arm", "half-width", "δ", "runs per arm to bring it below δ/2"]
        return [note, _table(header, lines, [34, 12, 16, 14, 24], given=True)]
