"""The thesis-vs-reproduction page's claims (directive ``thesis-comparison``, option ``:kind:``),
generated from the results files at build time, after every notebook has run: a compact overview
table (:func:`overview_table`: each claim, its verdict as a coloured word and its effect with its
interval, short cells only), then one block per claim (:func:`companion.blocks.claim_block`): its
statement, the thesis's figure, ours at each profile, the verdict with its numbers (and the sign-flip
test over seeds from six paired seeds on), each seed's paired difference, the power at δ,
the runs per arm that would decide, and δ, Δ, the secondary family and the claim's revisions folded
in a dropdown."""

from __future__ import annotations

import re
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

from .blocks import _secondary_list, claim_block, claim_id  # noqa: F401 (_secondary_list: the tests read it here)
from .rows import FULL, _decisive, _interval, _is_comparative, _load_rows, _role
from .tables import _name_nodes, _para, _small, _table, inline_nodes, verdict_badge


def _short_verdict(row) -> str:
    """A non-comparative row's verdict in a few words: ``holds``, ``does not hold``, ``no results
    file``, ``stale results file``, ``not reproduced yet``; one word per labelled part
    (``bin``: exploratory; ``table``: exploratory). The block gives the rest."""
    from thesislib.claims import STALE

    text = str(row.get("verdict") or "—").removeprefix("provisional: ")
    if text == STALE:
        return "stale results file"
    if text.startswith("no results file"):
        return "no results file"
    head = lambda part: " ".join(part.partition(" (")[0].partition(":")[0].split()[:4])
    labelled = [re.match(r"(`[^`]+`):\s*(.*)", part) for part in text.split("; ")]
    if all(labelled):
        return "; ".join(f"{m.group(1)}: {head(m.group(2))}" for m in labelled)
    return head(text.partition(";")[0])


def _overview_verdict(row) -> list[nodes.Node]:
    c = _decisive(row) if _is_comparative(row) else None
    para = nodes.paragraph()
    if c is not None:
        para += verdict_badge(c.verdict)
    else:
        para += nodes.strong("", "", *inline_nodes(_short_verdict(row)))
    marks = [m for m, holds in (("provisional", str(row.get("verdict", "")).startswith("provisional:")),
                                ("post hoc", bool(row.get("post_hoc")) and c is not None)) if holds]
    if marks:
        para += nodes.Text(" ")
        para += _small(", ".join(marks))
    return [para]


def _overview_effect(row, profile: str) -> list[nodes.Node]:
    """The decisive comparison's effect [interval] and unit, and below it in small type whose run it
    is (development, confirmatory)."""
    c = _decisive(row) if _is_comparative(row) else None
    if c is None:
        return [_para("—")]
    whose = _role(FULL) if row.get("primary_full") is not None else _role(profile)
    at = "" if abs(c.confidence - 0.95) < 1e-9 else f" at {100 * c.confidence:.3g} %"
    return [_para(_interval(c, row.get("unit")) + at), _para(whose, ["companion-where"])]


def _overview_claim(row) -> list[nodes.Node]:
    link = nodes.reference("", "", *_name_nodes(row), internal=True, refid=claim_id(row))
    return [nodes.paragraph("", "", link), *([_para(row["where"], ["companion-where"])] if row.get("where") else [])]


def overview_table(rows, kind: str | None, profile: str) -> nodes.table:
    """The overview of ``rows``: each claim (linked to its block, with where in the thesis), its
    verdict as a coloured word (or a non-comparative row's in a few words), and the effect with its
    interval of the comparison that gives the verdict, with whose run that is (development,
    confirmatory); without the effect's column where no row has a comparison (the design checks)."""
    effects = any(_decisive(r) is not None for r in rows if _is_comparative(r))  # else a column of dashes
    header = ["Claim", "Verdict" if kind != "design" else "Check", *(["Effect [95 % interval]"] if effects else [])]
    values = [[_overview_claim(r), _overview_verdict(r), *([_overview_effect(r, profile)] if effects else [])]
              for r in rows]
    table = _table(header, values, [44, 22, 34] if effects else [60, 40], given=True)
    table["classes"].append("companion-overview")
    return table


def comparison_table(rows, kind: str | None, profile: str) -> nodes.table:
    """Deprecated: the page's five-column table became :func:`overview_table` and a block per claim
    (:func:`comparison_blocks`); this name gives the overview, and goes in the next release."""
    import warnings

    warnings.warn("companion.comparison_table is now overview_table (and comparison_blocks)", DeprecationWarning,
                  stacklevel=2)
    return overview_table(rows, kind, profile)


def comparison_blocks(rows, kind: str | None, profile: str) -> list[nodes.Node]:
    """The overview table of ``rows`` (:func:`thesislib.claims.comparison_rows`), then one block per
    row (:func:`companion.blocks.claim_block`)."""
    return [overview_table(rows, kind, profile), *(claim_block(r, profile) for r in rows)]


class ThesisComparison(Directive):
    """The chapters' claims (:func:`thesislib.claims.all_claims`) of ``:kind:`` (or all) with this build's
    and the committed full results: an overview table, then a block per claim (:func:`comparison_blocks`)."""

    has_content = False
    option_spec = {"kind": lambda text: text.strip()}

    def run(self):
        from thesislib.claims import KINDS
        from thesislib.results import build_results

        kind = self.options.get("kind")
        if kind is not None and kind not in KINDS:
            raise self.error(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
        rows, profile, current, full = _load_rows(self.state.document.settings.env, kind)
        where = build_results(Path("results"), profile)[0].as_posix()
        note = nodes.paragraph(text=(f"Built at the {profile} profile ({_role(profile)}) from {len(current)} results "
                                     f"file(s) under {where}/ and {len(full)} under results/full/ ({_role(FULL)}). "
                                     "The overview links each claim to its block below."))
        if not rows:
            return [note, nodes.paragraph(text="No claim of this kind.")]
        return [note, *comparison_blocks(rows, kind, profile)]


class DeclaredWhen(Directive):
    """When the claims' δ and Δ were declared (:data:`thesislib.claims.DECLARED_WHEN`), and that each
    claim is tested on its own, with the number of primaries: the page's wording follows the history."""

    has_content = False

    def run(self):
        from thesislib.claims import DECLARED_WHEN, all_claims

        primaries = sum(c.primary is not None and not c.optional for c in all_claims())
        return [nodes.paragraph(text=DECLARED_WHEN),
                nodes.paragraph(text=(f"Each of the {primaries} comparative claims is tested on its own, at 95 %, "
                                      "without a correction across claims; only a claim's own family of secondary "
                                      "comparisons is corrected (Bonferroni)."))]
