"""The thesis's quantitative claims, each set beside what our notebooks measured.

Each claim is declared in its notebook's chapter object (``thesislib/<topic>/chapters.py``) and
reads that notebook's metrics through the chapter's schema (``m.param_counts``, not string keys).
The book's "Thesis vs reproduction" page is generated from these claims and the results files:
one row per claim, with the thesis's figure, ours at the ``book`` profile (or whichever profile
the book was built at), ours at ``full`` when a full run was committed, and a verdict computed
from our numbers. A claim whose notebook has not been written (or run) yet says so.

A *comparative* claim names its primary comparison (``primary``: it reads a
:class:`thesislib.stats.Comparison` from the metrics), which alone gives its verdict, and declares
in its chapter object its smallest effect that matters (δ, ``smallest_effect``, with a one-line
reason that does not refer to our results; :data:`DECLARED_WHEN` says when they were declared) and,
only where the thesis's number measures the same quantity as ours, the thesis's own effect (Δ,
``thesis_effect``: today only Table 4.2's, on D_d against D_d^no-pixel). The row's
verdict is the primary comparison judged with these δ and Δ (one of the five of
:data:`thesislib.stats.VERDICTS`), so that a results file written before they were declared is
read by today's rule. ``secondary`` reads the claim's family of secondary comparisons, whose
intervals the notebook took at the family's Bonferroni level; notebooks pass ``claim.effects`` to
their comparisons.

A claim is declared by keyword (``Claim(key=..., where=..., statement=..., thesis=..., ours=...)``)
inside its notebook's :class:`thesislib.profiles.Chapter`, which gives it its ``notebook``; the
row's thesis chapter is that chapter object's ``thesis_chapter``.

**Revisions.** A claim whose primary comparison, δ, Δ or rule was changed lists what it declared
before, each a :class:`Declaration` naming the commit that revised it and why (``revisions``,
oldest first; :data:`thesislib.declarations.REVISIONS` holds them, from the chapters modules'
history). Its row then
gives both readings: today's verdict, marked *post hoc* with the revising commit, and each earlier
declaration's verdict on the same results file, where that file still holds the comparison it read.

**Direction by construction.** A claim whose direction holds by construction (no module beats a
perfect one: ``direction_by_construction``) is judged on its size alone (:func:`size_verdict`):
*agrees* only when L > δ, *negligible* when H < δ, else *inconclusive*.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping

import numpy as np

from .profiles import chapters
from .results import changed_code
from .stats import EXPLORATORY, Comparison, runs_to_decide


KINDS = ("reproduction", "design", "beyond")

# When the claims' δ (and Δ) were declared, for the comparison page to say
DECLARED_WHEN = (
    "δ and Δ were first declared on 2026-12-16 (commit 05e1f4e), after our first intervals had been computed "
    "(2026-12-14 for notebooks 03, 05 and 06; 2026-12-15 for 07, 08 and 09, whose comparisons were shown in the "
    "notebooks before they had a claim) and after book runs of those notebooks, but before any full run of a "
    "notebook with a comparative claim (none has been committed); until then a verdict was the interval's sign "
    "alone. Their reasons cite the thesis or the application, not our results, except notebook 08's revised δ, "
    "which rests on how rare onsets are in our sequences. Later revisions are listed with "
    "each claim and dated by their commits: three were made after book runs had computed the comparison they "
    "replaced (notebook 08's anticipation scale and δ, 1a270e9; notebook 07's primary, e4028f4; notebook 09's, "
    "c441913), two at 3e1f0ec (issue 45: notebook 06's Table 4.2 contrast, notebook 03's by-construction rule), and "
    "notebook 03's at fb20d8c and 435f823 (issue 46), after book runs: the detector's score threshold chosen for the "
    "graph (every F1 primary with the detector's boxes), and its end-to-end claim moved to the ln F1 ratio with "
    "δ = ln 1.25, a change prompted by book numbers (δ = 0.03 was a third of the end-to-end F1), with the mix arm's "
    "claim new, its δ set after a one-seed exploratory mix reading had been shown. Three more came at 9c7ab73 "
    "(issue 49), after book runs: notebook 08's homography calibrated to the same closest gap as the module, its "
    "anticipation claim's comparator the rule that breaks the TTC rule's ties by distance (the predictor fitted on "
    "validation sequences), and notebook 09's primary read at the oracle's removal budget on the episodes whose "
    "target was found, where the matched threshold had been degenerate. One more came at 9b10e6b (issue 49), after "
    "book runs in which no pixel arm had beaten the rays-only control: notebook 07's gaps tested only where both views "
    "beat it on seen poses (the gate). A revised claim's verdict is "
    "marked post hoc, and each earlier declaration's verdict on the same data is shown beside it where the results "
    "file still holds it.")

# the words of a "smaller" verdict whose interval reaches 0 or below: the thesis's size is refuted, not the direction
DIRECTION_OPEN = "smaller than the thesis's effect; the direction is not established (the interval includes 0)"


def direction_open(c: Comparison) -> bool:
    """Whether ``c`` says "smaller" with an interval whose low end is 0 or below: H < Δ refutes the
    thesis's size, but not which arm is better."""
    return c.verdict == "smaller" and not c.low > 0


def verdict_words(c: Comparison, short: bool = False) -> str:
    """``c.verdict`` as the page writes it: a "smaller" whose interval includes 0 says that the
    direction is not established (``short``: in a few words, for a figure)."""
    if not direction_open(c):
        return c.verdict
    return "smaller, direction not established" if short else DIRECTION_OPEN


def size_verdict(low: float, high: float, smallest_effect: float) -> str:
    """The verdict of an effect whose direction holds by construction, on its size alone: "agrees"
    when L > δ (the effect is at least δ), "negligible" when H < δ, else "inconclusive"."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return "inconclusive"
    if low > smallest_effect:
        return "agrees"
    if high < smallest_effect:
        return "negligible"
    return "inconclusive"


def family_size(secondary: Mapping[str, Any]) -> int:
    """The Bonferroni m of a claim's family of secondary comparisons: those with a verdict (an
    exploratory row, of a single trained run, is shown but outside the family)."""
    return sum(1 for c in secondary.values() if isinstance(c, Comparison) and c.verdict != EXPLORATORY)


def _judge(c, smallest_effect, thesis_effect, by_construction: bool):
    """``c`` judged with δ and Δ, on its size alone where its direction holds by construction; what
    is no comparison (missing, stale) stays ``None``."""
    if not isinstance(c, Comparison):
        return None
    judged = c.judged(smallest_effect, thesis_effect)
    if by_construction and judged.verdict != EXPLORATORY and not c.gated:
        judged = replace(judged, verdict=size_verdict(c.low, c.high, smallest_effect))
    return judged


@dataclass(frozen=True, kw_only=True)
class Declaration:
    """What a comparative claim declared before a revision: what its primary comparison measured
    (``measured``: arms, data and scale) against which comparator, its δ with the reason then
    given (``None``: no δ declared), its Δ, whether it was judged on its size alone, and the
    commit that revised it (``revised_in``; an issue for a revision not yet committed) with a
    one-line ``reason``. ``since`` is the commit that declared it. ``primary`` reads the earlier
    comparison from a notebook's metrics (a ``MetricsView``) where today's results files still
    hold it; ``None`` where they do not."""

    measured: str
    comparator: str
    revised_in: str
    reason: str
    since: str = ""
    primary: Callable[[Any], Comparison] | None = None
    smallest_effect: float | None = None
    smallest_effect_reason: str = ""
    thesis_effect: float | None = None
    direction_by_construction: bool = False

    def __post_init__(self):
        for name in ("measured", "comparator", "revised_in", "reason"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip() or "\n" in value:
                raise ValueError(f"a declaration's {name} is one line of text; got {value!r}")
        if self.smallest_effect is not None and not self.smallest_effect_reason:
            raise ValueError(f"a declaration's smallest_effect needs its reason ({self.measured})")
        if self.direction_by_construction and self.smallest_effect is None:
            raise ValueError(f"a declaration judged on its size alone needs its δ ({self.measured})")

    def judge(self, c) -> Comparison | None:
        """``c`` judged as this declaration judged it (a gate declared after it does not apply)."""
        c = replace(c, gated=None) if isinstance(c, Comparison) else c
        return _judge(c, self.smallest_effect, self.thesis_effect, self.direction_by_construction)

    def described(self) -> str:
        """``"D_d − control (test frames), no δ"``: what it measured and with which δ and Δ."""
        delta = "no δ" if self.smallest_effect is None else f"δ = {self.smallest_effect:g}"
        thesis = "" if self.thesis_effect is None else f", Δ = {self.thesis_effect:g}"
        rule = ", judged on its size alone" if self.direction_by_construction else ""
        return f"{self.measured}, {delta}{thesis}{rule}"


def reads_comparison(*path: str) -> Callable[[Any], Comparison]:
    """A reader of the comparison at ``path`` of a notebook's metrics (``"comparisons", "bin",
    "f1_pred_boxes"``): typed by the chapter's schema, or a stored dict read back."""
    def read(m):
        node = getattr(m, path[0])
        for key in path[1:]:
            node = node[key]
        return node if isinstance(node, Comparison) else Comparison.from_dict(node)
    return read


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
    # a direction that holds by construction (no module beats a perfect one): judged on its size alone
    direction_by_construction: bool = False
    revisions: tuple[Declaration, ...] = ()  # what it declared before, oldest first (see the module's doc)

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
        if self.direction_by_construction and self.primary is None:
            raise ValueError(f"claim {self.key}: direction_by_construction judges a primary comparison; it has none")
        if not isinstance(self.revisions, tuple) or not all(isinstance(d, Declaration) for d in self.revisions):
            raise ValueError(f"claim {self.key}: revisions must be a tuple of Declaration, oldest first")
        if self.revisions and self.primary is None:
            raise ValueError(f"claim {self.key}: revisions are of a primary comparison; it has none")

    def judge(self, c) -> Comparison | None:
        """``c`` (the claim's primary comparison) judged with the claim's δ and Δ, on its size alone
        where its direction holds by construction; ``None`` for what is no comparison."""
        return _judge(c, self.smallest_effect, self.thesis_effect, self.direction_by_construction)

    @property
    def revised_in(self) -> str | None:
        """The commit of the last revision, from which today's declaration dates (``None``: never revised)."""
        return self.revisions[-1].revised_in if self.revisions else None

    @property
    def effects(self) -> dict[str, float | None]:
        """The keywords ``smallest_effect`` and ``thesis_effect`` of :func:`thesislib.stats.compare`."""
        return {"smallest_effect": self.smallest_effect, "thesis_effect": self.thesis_effect}


STALE = "the results file lacks this claim's numbers (made by older code: rerun its notebook)"


def stated(c, unit: str) -> str:
    """A verdict of :mod:`thesislib.stats` with its effect and interval, for the table (a "smaller"
    whose interval includes 0 says that the direction is not established)."""
    runs = c.n if isinstance(c.n, int) else f"{c.n[0]} vs {c.n[1]}"
    return (f"{c.verdict} (effect {c.effect:+.3f} {unit}, {100 * c.confidence:.3g} % interval [{c.low:+.3f}, "
            f"{c.high:+.3f}], {runs} run{'' if runs == 1 else 's'})" + (f": {DIRECTION_OPEN}" if direction_open(c) else "")
            + (f"; not tested: {c.gated}" if c.gated else ""))


def in_words(c: Comparison, first: str, second: str, unit: str = "") -> str:
    """A summary's sentence for a comparison of ``first`` (the arm the claim expects to be better)
    with ``second``, worded from its verdict alone: a winner is named only when the verdict names
    one, never from the point estimate."""
    shown = f"{c.effect:+.3g}{' ' + unit if unit else ''} [{c.low:+.3g}, {c.high:+.3g}]"
    return {
        "agrees": f"{first} does better than {second} ({shown}: agrees)",
        "smaller": (f"the thesis's effect of {first} over {second} is excluded from above: any advantage is below it; "
                    f"which of them is better is not established, the interval includes 0 ({shown}: smaller)"
                    if direction_open(c) else f"the thesis's effect of {first} over {second} is excluded from above: "
                    f"any advantage is below it ({shown}: smaller)"),
        "negligible": f"{first} and {second} differ by less than the smallest effect that matters ({shown}: negligible)",
        "differs": f"{second} does better than {first}, against the expected direction ({shown}: differs)",
        "inconclusive": (f"{first} against {second} is not tested, {c.gated} ({shown}: inconclusive)" if c.gated
                         else f"{first} and {second} are not distinguished at this scale ({shown}: inconclusive)"),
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


def _earlier_text(earlier: list[dict], unit: str) -> str:
    """The earlier declarations' verdicts on the same data, for the verdict's cell."""
    parts = []
    for e in earlier:
        d, c = e["declaration"], e["decisive"]
        said = ("not a comparison the results files hold" if d.primary is None else
                "not in this results file" if c is None else stated(c, unit))
        parts.append(f"as declared until {d.revised_in} ({d.described()}): {said}")
    return "; ".join(parts)


def comparison_rows(results: Mapping[str, Mapping[str, Any]], full: Mapping[str, Mapping[str, Any]],
                    kind: str | None = None) -> list[dict[str, Any]]:
    """One row per claim (of ``kind``, or all): where, statement, thesis, ours (this build's
    profile), ours (full), verdict; for a comparative claim also its primary comparison (judged
    with the claim's δ and Δ, :meth:`Claim.judge`) of this build and of the full run, its secondary
    ones and their Bonferroni m (``family_size``), δ, Δ and their reasons, the unit, and the runs per
    arm that would bring the interval's half-width below δ/2. A revised claim's row also has
    ``post_hoc`` (the commit from which today's declaration dates) and ``earlier``: per earlier
    :class:`Declaration`, its reading of the same results files (``primary``, ``primary_full`` and
    the one that decides, ``decisive``; ``None`` where the file does not hold it); its verdict says
    both. An optional claim has a row only when one of the two holds its notebook's results file."""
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

        primary, primary_full = claim.judge(read(claim.primary, results)), claim.judge(read(claim.primary, full))
        earlier = []
        for d in claim.revisions:
            now, at_full = d.judge(read(d.primary, results)), d.judge(read(d.primary, full))
            earlier.append({"declaration": d, "primary": now, "primary_full": at_full,
                            "decisive": at_full if at_full is not None else now})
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
            if decisive is not None and claim.revisions:
                verdict += f"; post hoc (declared at {claim.revised_in}); " + _earlier_text(earlier, claim.unit)
        else:
            verdict = read(claim.verdict, full if claim.notebook in full else results) or "—"
        if older and claim.notebook in full and verdict != STALE:
            verdict = f"provisional: {verdict}"
        secondary = read(claim.secondary, full if claim.notebook in full else results)
        secondary = secondary if isinstance(secondary, Mapping) else {}
        rows.append({"key": claim.key, "short": claim.short or claim.key, "notebook": claim.notebook, "kind": claim.kind,
                     "chapter": held_by.thesis_chapter_name,
                     "where": claim.where, "claim": claim.statement, "thesis": claim.thesis,
                     "ours": ours or "—", "ours_full": ours_full or "—", "verdict": verdict,
                     "primary": primary, "primary_full": primary_full, "unit": claim.unit,
                     "smallest_effect": claim.smallest_effect, "smallest_effect_reason": claim.smallest_effect_reason,
                     "thesis_effect": claim.thesis_effect, "thesis_effect_reason": claim.thesis_effect_reason,
                     "direction_by_construction": claim.direction_by_construction,
                     "post_hoc": claim.revised_in, "earlier": earlier,
                     "runs_to_decide": None if decisive is None else runs_to_decide(decisive),
                     "secondary": secondary, "family_size": family_size(secondary)})
    return rows


def _chapter_of_notebook() -> dict[str, str]:
    """Each notebook's number (``"06"``) -> its thesis chapter as the book names it (``"Chapter 4"``),
    from the chapter objects (:attr:`thesislib.profiles.Chapter.thesis_chapter_name`)."""
    return {name[:2]: ch.thesis_chapter_name for name, ch in chapters().items()}


# names removed from this module, still readable with a DeprecationWarning: name -> (what replaces it, its value)
_DEPRECATED = {"CHAPTER_OF_NOTEBOOK": ("a chapter object's thesis_chapter_name "
                                       "(thesislib.profiles.chapters()[notebook].thesis_chapter_name)",
                                       _chapter_of_notebook)}


def __getattr__(name: str):
    """Deprecated names (PEP 562): ``CHAPTER_OF_NOTEBOOK``, the mapping of a notebook's number to its
    thesis chapter that the chapter objects replaced, computed from them, with a DeprecationWarning."""
    if name in _DEPRECATED:
        import warnings

        instead, value = _DEPRECATED[name]
        warnings.warn(f"thesislib.claims.{name} is deprecated: read {instead}", DeprecationWarning, stacklevel=2)
        return value()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
