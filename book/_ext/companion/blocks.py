"""One claim's block on the thesis-vs-reproduction page (:func:`claim_block`): its statement and
where in the thesis, the thesis's figure, ours at each profile, the verdict as a coloured word with
its effect and interval (and, from six paired seeds on, the sign-flip test over seeds beside it), each
seed's paired difference and any failed run (:mod:`companion.seeds`), the power at δ and the runs
per arm that would decide, and, folded in a
dropdown (sphinx-design's), δ and Δ with their reasons, the secondary family with its m and, for a
revised claim, *post hoc* with the revising commit and each earlier declaration's verdict."""

from __future__ import annotations

import math
from dataclasses import replace

from docutils import nodes

from .rows import (FULL_LABEL, _build_label, _decisive, _delta, _fewest_runs, _has_full, _interval, _is_comparative,
                   _primary_label, _readings, _runs, _size, _thesis_delta, _with_unit)
from .scale import _decide_cell
from .seeds import seeds_disagree_text, seeds_paragraph, sign_flip_text
from .tables import _field_list, _name_nodes, _para, _small, inline_nodes, verdict_badge


def claim_id(row) -> str:
    """The block's HTML id, which the overview links to: ``claim-<key>``."""
    return nodes.make_id(f"claim-{row.get('key', '')}")


def _runs_per_arm(c) -> str:
    """``5 runs per arm``, ``1 run per arm``, ``5 and 3 runs per arm``."""
    return f"{_runs(c)} run{'' if c.n == 1 else 's'} per arm"


def _confidence(c) -> str:
    return f"{100 * c.confidence:.3g} %"


def _reading_line(c, unit: str | None, label: str | None = None, note: str = "",
                  beside: str | None = None) -> nodes.paragraph:
    """``[verdict] effect [low, high] unit, n runs per arm, 95 % interval`` (``beside``: after the
    interval, such as the sign-flip test over seeds; ``label``: whose reading it is; ``note``: after
    it). A "smaller" whose interval includes 0 says that the direction is not established."""
    from thesislib.claims import direction_open

    text = f" {_interval(c, unit)}, {_runs_per_arm(c)}, {_confidence(c)} interval"
    if beside:
        text += f"; {beside}"
    if direction_open(c):
        text += "; the direction is not established (the interval includes 0)"
    para = nodes.paragraph("", "", verdict_badge(c.verdict), *inline_nodes(text), classes=["companion-reading"])
    if label or note:
        para += nodes.Text(" ")
        para += _small("· " + ", ".join(x for x in (label, note) if x))
    return para


def _power_text(row, c) -> str:
    """``42 % at 5 runs per arm`` (:func:`thesislib.stats.power_at_delta`: the chance that this
    design finds an interval above 0 if the true effect were δ), or why it cannot be said."""
    from thesislib.stats import power_at_delta

    if _fewest_runs(c) < 2:
        return "cannot be said: one run"
    if not (math.isfinite(c.low) and math.isfinite(c.high)):
        return "cannot be said: unbounded"
    delta = c.smallest_effect if c.smallest_effect is not None else _delta(row)
    if delta is None:
        return "cannot be said: no δ"
    power = power_at_delta(c if c.smallest_effect is not None else replace(c, smallest_effect=delta))
    if power is None:
        return "cannot be said"
    said = "below 1 %" if power < 0.005 else "above 99 %" if power > 0.995 else f"{100 * power:.0f} %"
    return f"{said} at {_runs_per_arm(c)}"


def _decide_text(row, c) -> str:
    """The runs per arm at which the half-width would fall below δ/2 (:func:`thesislib.stats.runs_to_decide`),
    "no number of runs: only more test items" for :data:`thesislib.stats.NEVER`, or why it cannot be said."""
    return _decide_cell(row, c, per_arm=True)


def _per_reading(row, profile: str, text) -> list[nodes.Node]:
    """One paragraph per reading, each labelled when there are two."""
    readings = _readings(row, profile)
    if len(readings) == 1:
        return [_para(text(row, readings[0][2]))]
    return [_para(f"{label}: {text(row, c)}") for _, label, c in readings]


def _verdict_body(row, profile: str) -> list[nodes.Node]:
    """The verdict's field: each reading's coloured word with its effect and interval (the one that
    gives the verdict marked when there are two) and, from six paired seeds on, the sign-flip test
    over seeds beside it, with a sentence where the two disagree; provisional and post hoc where
    they hold."""
    readings = _readings(row, profile)
    if not readings:  # no results file, or one made before this claim's numbers existed
        return [_para(row.get("verdict") or "—")]
    unit = row.get("unit")
    body, notes = [], []
    for _, label, c in readings:
        gives = len(readings) > 1 and c is _decisive(row)
        body.append(_reading_line(c, unit, label, "gives the verdict" if gives else "", sign_flip_text(c)))
        disagree = seeds_disagree_text(c)
        if disagree:
            notes.append(f"{label}: {disagree}" if len(readings) > 1 else disagree)
    if str(row.get("verdict", "")).startswith("provisional:"):
        notes.append("provisional: the full results file was made by older code (rerun its notebook)")
    if row.get("post_hoc"):
        notes.append(f"post hoc: revised at {row['post_hoc']} (the earlier declarations' verdicts: under Details)")
    body += [_para(n, ["companion-note"]) for n in notes]
    return body


def _plain_verdict(row) -> list[nodes.Node]:
    """A non-comparative row's verdict: its word (``holds``) in bold, the rest as the row says it."""
    text = row.get("verdict") or "—"
    head, sep, rest = text.partition(" (")
    return [nodes.paragraph("", "", nodes.strong("", "", *inline_nodes(head)), *inline_nodes(sep + rest))]


def _seeds_body(row, profile: str) -> list[nodes.Node]:
    """The seeds' field: per reading (labelled where there are two), each paired seed's difference as
    a strip of dots on the δ axis and in words, and its failed runs (:mod:`companion.seeds`)."""
    readings = _readings(row, profile)
    return [seeds_paragraph(c, row.get("unit"), _delta(row), label if len(readings) > 1 else None)
            for _, label, c in readings]


def _earlier_items(row, profile: str) -> nodes.bullet_list:
    """Each earlier declaration, oldest first: what it measured, against which comparator, with which
    δ and Δ, when it was declared and revised and why, and its verdict on the same data."""
    items = nodes.bullet_list(classes=["companion-earlier"])
    for e in row.get("earlier") or ():
        d, c = e["declaration"], e.get("decisive")
        since = f"declared at {d.since}, " if d.since else ""
        head = _para(f"As declared until {d.revised_in} ({since}revised: {d.reason}): {d.described()}; "
                     f"against {d.comparator}.")
        if d.primary is None:
            said = _para("Its verdict: not a comparison the results files hold.")
        elif c is None:
            said = _para("Its verdict: not in this build's results files.")
        else:
            label = FULL_LABEL if e.get("primary_full") is not None else _build_label(profile)
            said = _reading_line(c, row.get("unit"), label)
            said.insert(0, nodes.Text("Its verdict on the same data: "))
        items += nodes.list_item("", head, said)
    return items


def _secondary_list(secondary: dict, unit: str | None) -> list[nodes.Node]:
    """``secondary (Bonferroni, m = …)`` and one item per comparison: name: effect [interval] verdict;
    m counts the comparisons with a verdict (:func:`thesislib.claims.family_size`), not the
    exploratory rows of a single trained run, which the notebooks leave out of the family."""
    from thesislib.claims import family_size, verdict_words

    if not secondary:
        return []
    items = nodes.bullet_list(classes=["companion-secondary"])
    for name, c in secondary.items():
        items += nodes.list_item("", _para(f"{name}: {_interval(c, unit)} at {_confidence(c)}, "
                                           f"{verdict_words(c)}"))
    m, outside = family_size(secondary), len(secondary) - family_size(secondary)
    return [_para(f"secondary (one family, Bonferroni: m = {m}, each at 1 − 0.05/m"
                  + (f"; {outside} exploratory row{'s' if outside > 1 else ''} outside it" if outside else "") + "):",
                  ["companion-secondary"]), items]


def _dropdown(title: str, children) -> nodes.container:
    """sphinx-design's dropdown, closed: the container its ``dropdown`` directive makes, which its
    HTML post-transform turns into ``<details class="sd-sphinx-override sd-dropdown sd-card">`` with
    the title as ``<summary>`` (no script: the browser's own details element). Where sphinx-design is
    not loaded it stays a plain container with its title as a rubric."""
    node = nodes.container("", is_div=True, design_component="dropdown", opened=False, type="dropdown",
                           has_title=True, icon=None, chevron=None,
                           container_classes=["sd-mb-3", "companion-details"], title_classes=[], body_classes=[])
    node += nodes.rubric(title, "", *inline_nodes(title))
    node.extend(children)
    return node


def details_title(row) -> str:
    """The dropdown's title: what it holds, in a line (the secondary family with its m)."""
    parts = ["δ and Δ"]
    secondary = row.get("secondary") or {}
    if secondary:
        from thesislib.claims import family_size

        m = family_size(secondary)
        parts.append(f"secondary family (m = {m})" if m else "secondary comparisons (exploratory)")
    if row.get("post_hoc"):
        parts.append("earlier declarations (post hoc)")
    return "Details: " + ", ".join(parts)


def _details(row, profile: str) -> nodes.container:
    """The dropdown of a comparative claim: δ and Δ with their reasons, the rule where the direction
    holds by construction, the secondary family with its m, and the claim's revisions."""
    unit = row.get("unit")
    delta, thesis = _delta(row), _thesis_delta(row)
    reason = lambda key: f": {row[key]}" if row.get(key) else ""
    children = [
        _para(_with_unit(f"δ = {_size(delta)}", unit if delta is not None else None)
              + reason("smallest_effect_reason"), ["companion-note"]),
        _para((_with_unit(f"Δ = {_size(thesis)}", unit) if thesis is not None else "Δ: not stated")
              + reason("thesis_effect_reason"), ["companion-note"]),
    ]
    if row.get("direction_by_construction"):
        children.append(_para("The direction holds by construction, so the size alone is judged: agrees only "
                              "when L > δ, negligible when H < δ, else inconclusive.", ["companion-note"]))
    children += _secondary_list(row.get("secondary") or {}, unit)
    if row.get("post_hoc"):
        children.append(_para(f"**Post hoc.** This claim was revised; today's declaration dates from "
                              f"{row['post_hoc']}. Its earlier declarations, oldest first, each with its "
                              "verdict on the same data:", ["companion-note"]))
        children.append(_earlier_items(row, profile))
    return _dropdown(details_title(row), children)


def claim_block(row, profile: str) -> nodes.container:
    """The block of one row of :func:`thesislib.claims.comparison_rows` (see the module's doc), with
    the HTML id :func:`claim_id`."""
    c = _decisive(row)
    verdict = c.verdict if c is not None else "none"
    block = nodes.container(classes=["companion-claim", f"companion-claim-{verdict}"], ids=[claim_id(row)])
    key, short = row.get("key", ""), row.get("short") or row.get("key", "")
    where = " · ".join(x for x in (row.get("where"), row.get("notebook")) if x)
    title = nodes.paragraph("", "", nodes.strong("", "", *_name_nodes(row)), classes=["companion-claim-title"])
    title += nodes.Text(" ")
    title += _small(" · ".join(x for x in (f"`{key}`" if short != key else "", where) if x))
    block += title
    block += _para(row.get("claim", ""), ["companion-statement"])
    fields = [("Thesis", row.get("thesis") or "—"), (f"Ours, {_build_label(profile)}", row.get("ours") or "—")]
    if _has_full(row):
        fields.append((f"Ours, {FULL_LABEL}", row.get("ours_full") or "—"))
    if not _is_comparative(row):
        block += _field_list(fields + [("Verdict" if row.get("kind") != "design" else "Check", _plain_verdict(row))])
        return block
    if _primary_label(row):
        fields.append(("Primary comparison", _primary_label(row)))
    fields.append(("Verdict", _verdict_body(row, profile)))
    if _readings(row, profile):
        fields.append(("Each seed", _seeds_body(row, profile)))
        fields.append(("Power at δ", _per_reading(row, profile, _power_text)))
        fields.append(("Runs to decide", _per_reading(row, profile, _decide_text)))
    block += _field_list(fields)
    block += _details(row, profile)
    return block
