"""The thesis's quantitative claims, each set beside what our notebooks measured.

Each claim is declared in its notebook's chapter object (``thesislib/<topic>/chapters.py``) and
reads that notebook's metrics through the chapter's schema (``m.param_counts``, not string keys).
The book's "Thesis vs reproduction" page is generated from these claims and the results files:
one row per claim, with the thesis's figure, ours at the ``book`` profile (or whichever profile
the book was built at), ours at ``full`` when a full run was committed, and a verdict computed
from our numbers. A claim whose notebook has not been written (or run) yet says so.

A *comparative* claim names its primary comparison (``primary``: it reads a
:class:`thesislib.stats.Comparison` from the metrics), which alone gives its verdict, and declares
before any data, in its chapter object, its smallest effect that matters (δ, ``smallest_effect``,
with a one-line reason that does not refer to our results) and, only where the thesis's number
measures the same quantity as ours, the thesis's own effect (Δ, ``thesis_effect``). The row's
verdict is the primary comparison judged with these δ and Δ (one of the five of
:data:`thesislib.stats.VERDICTS`), so that a results file written before they were declared is
read by today's rule. ``secondary`` reads the claim's family of secondary comparisons, whose
intervals the notebook took at the family's Bonferroni level; notebooks pass ``claim.effects`` to
their comparisons.

A claim is declared by keyword (``Claim(key=..., where=..., statement=..., thesis=..., ours=...)``)
inside its notebook's :class:`thesislib.profiles.Chapter`, which gives it its ``notebook``; the
row's thesis chapter is that chapter object's ``thesis_chapter``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .profiles import chapters
from .results import changed_code
from .stats import Comparison, runs_to_decide


KINDS = ("reproduction", "design", "beyond")


@dataclass(frozen=True, kw_only=True)
class Claim:
    """One claim of the thesis and how our notebook's metrics test it; every field by keyword."""

    key: str
    where: str  # section, figure or table of the thesis
    statement: str  # the claim, in our words
    thesis: str  # the thesis's figure
    # the notebook that measures it: left out, the Chapter that holds the claim binds its own; named
    # only for a variant of that notebook ("03_relationship_models-vmrd": a run on data we cannot ship)
    notebook: str = ""
    ours: Callable[[Any], str] | None = None  # our figure, from that notebook's metrics (a MetricsView)
    verdict: Callable[[Any], str] | None = None  # agrees / differs, from that notebook's metrics
    optional: bool = False  # a row only when a results file exists (a run on data we cannot ship)
    kind: str = "reproduction"  # reproduction: the thesis's claim tested; design: what our data or setup contains;
    # beyond: the thesis's argument tested where the thesis did not
    short: str = ""  # a few words for the forest plot's line
    primary: Callable[[Any], Comparison] | None = None  # comparative claims: the comparison that gives the verdict
    primary_label: str = ""  # what the primary comparison compares, before its verdict in the table
    secondary: Callable[[Any], Mapping[str, Comparison]] | None = None  # the family of secondary comparisons
    unit: str = ""  # the effect's unit
    smallest_effect: float | None = None  # δ: the smallest effect that would matter, in the effect's unit
    smallest_effect_reason: str = ""
    thesis_effect: float | None = None  # Δ: the thesis's own effect, where its number measures the same quantity
    thesis_effect_reason: str = ""

    def __post_init__(self):
        if not isinstance(self.notebook, str):
            raise ValueError(f"claim {self.key}: notebook must be a notebook's name (or left out); got "
                             f"{self.notebook!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {self.kind!r}")
        if self.primary is not None and (self.smallest_effect is None or not self.smallest_effect_reason):
            raise ValueError(f"claim {self.key}: a comparative claim declares smallest_effect and its reason")
        if self.thesis_effect is not None and not self.thesis_effect_reason:
            raise ValueError(f"claim {self.key}: thesis_effect needs thesis_effect_reason (where the thesis says it)")

    @property
    def effects(self) -> dict[str, float | None]:
        """The keywords ``smallest_effect`` and ``thesis_effect`` of :func:`thesislib.stats.compare`."""
        return {"smallest_effect": self.smallest_effect, "thesis_effect": self.thesis_effect}


STALE = "the results file lacks this claim's numbers (made by older code: rerun its notebook)"


def stated(c, unit: str) -> str:
    """A verdict of :mod:`thesislib.stats` with its effect and interval, for the table."""
    runs = c.n if isinstance(c.n, int) else f"{c.n[0]} vs {c.n[1]}"
    return (f"{c.verdict} (effect {c.effect:+.3f} {unit}, {100 * c.confidence:.3g} % interval [{c.low:+.3f}, "
            f"{c.high:+.3f}], {runs} run{'' if runs == 1 else 's'})")


def in_words(c: Comparison, first: str, second: str, unit: str = "") -> str:
    """A summary's sentence for a comparison of ``first`` (the arm the claim expects to be better)
    with ``second``, worded from its verdict alone: a winner is named only when the verdict names
    one, never from the point estimate."""
    shown = f"{c.effect:+.3g}{' ' + unit if unit else ''} [{c.low:+.3g}, {c.high:+.3g}]"
    return {
        "agrees": f"{first} does better than {second} ({shown}: agrees)",
        "smaller": (f"the thesis's effect of {first} over {second} is excluded from above: any advantage is below it "
                    f"({shown}: smaller)"),
        "negligible": f"{first} and {second} differ by less than the smallest effect that matters ({shown}: negligible)",
        "differs": f"{second} does better than {first}, against the expected direction ({shown}: differs)",
        "inconclusive": f"{first} and {second} are indistinguishable at this scale ({shown}: inconclusive)",
    }.get(c.verdict, f"{first} against {second}: {shown}, {c.verdict} (one run: no verdict)")


def all_claims() -> tuple[Claim, ...]:
    """Every chapter's claims, in book order."""
    return tuple(claim for _, claim in _claims_by_chapter())


def _claims_by_chapter():
    """Every claim with the chapter object that holds it, in book order."""
    return [(ch, claim) for ch in chapters().values() for claim in ch.claims]


def older_code(record: Mapping[str, Any], root=None) -> str | None:
    """``None`` when ``record`` was made by today's thesislib code; else a note naming the modules
    changed since (or saying that it cannot tell): those its notebook uses
    (:func:`thesislib.results.changed_code`)."""
    changed = changed_code(record, root)
    if changed is None:
        return "made by code of unknown revision"
    if not changed:
        return None
    names = ", ".join(p.removeprefix("thesislib/") for p in changed[:6]) + (", …" if len(changed) > 6 else "")
    return f"made by older code: {names} changed since"


def comparison_rows(results: Mapping[str, Mapping[str, Any]], full: Mapping[str, Mapping[str, Any]],
                    kind: str | None = None) -> list[dict[str, Any]]:
    """One row per claim (of ``kind``, or all): where, statement, thesis, ours (this build's
    profile), ours (full), verdict; for a comparative claim also its primary comparison (judged
    with the claim's δ and Δ) of this build and of the full run, its secondary ones, δ, Δ and their
    reasons, the unit, and the runs per arm that would bring the interval's half-width below δ/2. An
    optional claim has a row only when one of the two holds its notebook's results file."""
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    rows, older_of = [], {}
    for held_by, claim in _claims_by_chapter():
        if kind is not None and claim.kind != kind:
            continue
        if claim.optional and claim.notebook not in results and claim.notebook not in full:
            continue
        def read(reader, records):
            rec = records.get(claim.notebook)
            if rec is None or reader is None:
                return None
            try:
                return reader(held_by.view(rec["metrics"]))
            except (KeyError, TypeError, IndexError):  # a file written before this claim's numbers existed
                return STALE

        judge = lambda c: c.judged(claim.smallest_effect, claim.thesis_effect) if isinstance(c, Comparison) else None
        primary, primary_full = judge(read(claim.primary, results)), judge(read(claim.primary, full))
        ours, ours_full = read(claim.ours, results), read(claim.ours, full)
        if ours_full not in (None, STALE) and claim.notebook not in older_of:  # once per notebook
            older_of[claim.notebook] = older_code(full[claim.notebook])
        older = older_of.get(claim.notebook) if ours_full not in (None, STALE) else None
        if older:
            ours_full += f" ({older})"
        decisive = primary_full if primary_full is not None else primary
        if claim.ours is None:
            verdict = "not reproduced yet"
        elif ours is None and ours_full is None:
            verdict = f"no results file for {claim.notebook}"
        elif claim.primary is not None:
            verdict = STALE if decisive is None else \
                (f"{claim.primary_label}: " if claim.primary_label else "") + stated(decisive, claim.unit)
        else:
            verdict = read(claim.verdict, full if claim.notebook in full else results) or "—"
        if older and claim.notebook in full and verdict != STALE:
            verdict = f"provisional: {verdict}"
        secondary = read(claim.secondary, full if claim.notebook in full else results)
        rows.append({"key": claim.key, "short": claim.short or claim.key, "notebook": claim.notebook, "kind": claim.kind,
                     "chapter": held_by.thesis_chapter_name,
                     "where": claim.where, "claim": claim.statement, "thesis": claim.thesis,
                     "ours": ours or "—", "ours_full": ours_full or "—", "verdict": verdict,
                     "primary": primary, "primary_full": primary_full, "unit": claim.unit,
                     "smallest_effect": claim.smallest_effect, "smallest_effect_reason": claim.smallest_effect_reason,
                     "thesis_effect": claim.thesis_effect, "thesis_effect_reason": claim.thesis_effect_reason,
                     "runs_to_decide": None if decisive is None else runs_to_decide(decisive),
                     "secondary": secondary if isinstance(secondary, Mapping) else {}})
    return rows
