"""The thesis's quantitative claims, each set beside what our notebooks measured.

Each claim is declared in its notebook's chapter object (``thesislib/<topic>/chapters.py``) and
reads that notebook's metrics through the chapter's schema (``m.param_counts``, not string keys).
The book's "Thesis vs reproduction" page is generated from these claims and the results files:
one row per claim, with the thesis's figure, ours at the ``book`` profile (or whichever profile
the book was built at), ours at ``full`` when a full run was committed, and a verdict computed
from our numbers. A claim whose notebook has not been written (or run) yet says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .profiles import chapter, chapters
from .results import changed_code


@dataclass(frozen=True)
class Claim:
    key: str
    where: str  # section, figure or table of the thesis
    statement: str  # the claim, in our words
    thesis: str  # the thesis's figure
    notebook: str  # the notebook that measures it
    ours: Callable[[Any], str] | None = None  # our figure, from that notebook's metrics (a MetricsView)
    verdict: Callable[[Any], str] | None = None  # agrees / differs, from that notebook's metrics
    optional: bool = False  # a row only when a results file exists (a run on data we cannot ship)
    kind: str = "reproduction"  # reproduction: the thesis's claim tested; design: what our data or setup contains;
    # beyond: the thesis's argument tested where the thesis did not


KINDS = ("reproduction", "design", "beyond")
STALE = "the results file lacks this claim's numbers (made by older code: rerun its notebook)"


def stated(c, unit: str) -> str:
    """A verdict of :mod:`thesislib.stats` with its effect and interval, for the table."""
    runs = c.n if isinstance(c.n, int) else f"{c.n[0]} vs {c.n[1]}"
    return (f"{c.verdict} (effect {c.effect:+.3f} {unit}, 95 % interval [{c.low:+.3f}, {c.high:+.3f}], "
            f"{runs} run{'' if runs == 1 else 's'})")


def all_claims() -> tuple[Claim, ...]:
    """Every chapter's claims, in book order."""
    return tuple(claim for ch in chapters().values() for claim in ch.claims)


def older_code(record: Mapping[str, Any], root=None) -> str | None:
    """``None`` when ``record`` was made by today's thesislib code; else a note naming the modules
    changed since (or saying that it cannot tell)."""
    changed = changed_code(record, root)
    if changed is None:
        return "made by code of unknown revision"
    if not changed:
        return None
    names = ", ".join(p.removeprefix("thesislib/") for p in changed[:6]) + (", …" if len(changed) > 6 else "")
    return f"made by older code: {names} changed since"


def comparison_rows(results: Mapping[str, Mapping[str, Any]], full: Mapping[str, Mapping[str, Any]],
                    kind: str | None = None) -> list[dict[str, str]]:
    """One row per claim (of ``kind``, or all): where, statement, thesis, ours (this build's
    profile), ours (full), verdict. An optional claim has a row only when one of the two holds its
    notebook's results file."""
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    rows, older_of = [], {}
    for claim in all_claims():
        if kind is not None and claim.kind != kind:
            continue
        if claim.optional and claim.notebook not in results and claim.notebook not in full:
            continue
        def read(reader, records):
            rec = records.get(claim.notebook)
            if rec is None or reader is None:
                return None
            try:
                return reader(chapter(claim.notebook).view(rec["metrics"]))
            except (KeyError, TypeError, IndexError):  # a file written before this claim's numbers existed
                return STALE

        ours, ours_full = read(claim.ours, results), read(claim.ours, full)
        if ours_full not in (None, STALE) and claim.notebook not in older_of:  # once per notebook
            older_of[claim.notebook] = older_code(full[claim.notebook])
        older = older_of.get(claim.notebook) if ours_full not in (None, STALE) else None
        if older:
            ours_full += f" ({older})"
        if claim.ours is None:
            verdict = "not reproduced yet"
        elif ours is None and ours_full is None:
            verdict = f"no results file for {claim.notebook}"
        else:
            verdict = read(claim.verdict, full if claim.notebook in full else results) or "—"
            if older and claim.notebook in full:
                verdict = f"provisional: {verdict}"
        rows.append({"where": claim.where, "claim": claim.statement, "thesis": claim.thesis,
                     "ours": ours or "—", "ours_full": ours_full or "—", "verdict": verdict})
    return rows
