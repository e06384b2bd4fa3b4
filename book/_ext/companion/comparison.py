"""The thesis-vs-reproduction table (directive ``thesis-comparison``), generated from the results
files at build time, after every notebook has run: one row per claim, the cells' inline Markdown
rendered, δ, Δ, the effect with its interval, the verdict and the claim's secondary comparisons in
one compact column."""

from __future__ import annotations

from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

from .rows import _delta, _has_full, _interval, _is_comparative, _load_rows, _runs, _size, _thesis_delta, _with_unit
from .tables import _para, _table, inline_nodes


def _claim_cell(row) -> list[nodes.Node]:
    """The claim, then where in the thesis and which notebook, in small type."""
    where = " · ".join(x for x in (row.get("where"), row.get("notebook")) if x)
    return [_para(row.get("claim", "")), *([_para(where, ["companion-where"])] if where else [])]


def _effect_line(label: str, c, unit: str | None, with_verdict: bool) -> nodes.paragraph:
    """``effect [low, high] unit, n runs per arm, 95 % interval`` (and the verdict)."""
    from thesislib.claims import verdict_words

    return _para(f"{label}{_interval(c, unit)}, {_runs(c)} runs per arm, {100 * c.confidence:.3g} % interval"
                 + (f": {verdict_words(c)}" if with_verdict else ""), ["companion-effect"])


def _secondary_list(secondary: dict, unit: str | None) -> list[nodes.Node]:
    """``secondary (Bonferroni, m = …)`` and one item per comparison: name: effect [interval] verdict;
    m counts the comparisons with a verdict (:func:`thesislib.claims.family_size`), not the
    exploratory rows of a single trained run, which the notebooks leave out of the family."""
    from thesislib.claims import family_size, verdict_words

    if not secondary:
        return []
    items = nodes.bullet_list(classes=["companion-secondary"])
    for name, c in secondary.items():
        items += nodes.list_item("", _para(f"{name}: {_interval(c, unit)} at {100 * c.confidence:.3g} %, "
                                           f"{verdict_words(c)}"))
    m, outside = family_size(secondary), len(secondary) - family_size(secondary)
    return [_para(f"secondary (one family, Bonferroni: m = {m}, each at 1 − 0.05/m"
                  + (f"; {outside} exploratory row{'s' if outside > 1 else ''} outside it" if outside else "") + "):",
                  ["companion-secondary"]), items]


def _verdict_cell(row) -> list[nodes.Node]:
    """The verdict in bold; for a comparative claim also the effect with its interval (this build
    and full), δ and Δ with their reasons, and the secondary comparisons."""
    cell = [nodes.paragraph("", "", nodes.strong("", "", *inline_nodes(row.get("verdict", ""))))]
    if not _is_comparative(row):
        return cell
    unit = row.get("unit")
    both = row.get("primary") is not None and row.get("primary_full") is not None  # then say whose verdict is whose
    if row.get("primary") is not None:
        cell.append(_effect_line("this build: " if both else "", row["primary"], unit, both))
    if row.get("primary_full") is not None:
        cell.append(_effect_line("full: ", row["primary_full"], unit, both))
    delta, thesis = _delta(row), _thesis_delta(row)
    reason = lambda key: f": {row[key]}" if row.get(key) else ""
    cell.append(_para(_with_unit(f"δ = {_size(delta)}", unit if delta is not None else None)
                      + reason("smallest_effect_reason"), ["companion-note"]))
    cell.append(_para((_with_unit(f"Δ = {_size(thesis)}", unit) if thesis is not None else "Δ: not stated")
                      + reason("thesis_effect_reason"), ["companion-note"]))
    return cell + _secondary_list(row.get("secondary") or {}, unit)


def comparison_table(rows, kind: str | None, profile: str) -> nodes.table:
    """The table of ``rows`` (:func:`thesislib.claims.comparison_rows`): claim (with where and the
    notebook), the thesis's figure, ours at this build's profile, ours at full (only when some row
    has full results) and the verdict with its numbers."""
    full = any(_has_full(r) for r in rows)
    header = ["Claim", "Thesis's figure", f"Ours ({profile} profile)", *(["Ours (full profile)"] if full else []),
              "Verdict" if kind != "design" else "Check"]
    widths = [28, 18, 22, 16, 26] if full else [30, 20, 24, 26]
    values = [[_claim_cell(r), [_para(r.get("thesis", ""))], [_para(r.get("ours", ""))],
               *([[_para(r.get("ours_full", ""))]] if full else []), _verdict_cell(r)] for r in rows]
    return _table(header, values, widths, given=True)


class ThesisComparison(Directive):
    """The rows of the chapters' claims (:func:`thesislib.claims.all_claims`) with this build's and the committed full results."""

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
        note = nodes.paragraph(text=(f"Built at the {profile} profile from {len(current)} results file(s) under "
                                     f"{where}/ and {len(full)} under results/full/."))
        if not rows:
            return [note, nodes.paragraph(text="No claim of this kind.")]
        return [note, comparison_table(rows, kind, profile)]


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
