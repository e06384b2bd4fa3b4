"""The docutils pieces the directives build with: tables whose cells are strings or nodes, and the
inline Markdown (code, bold) of the claims' cells."""

from __future__ import annotations

import re

from docutils import nodes


def _cell(value) -> nodes.entry:
    """A table cell from a string (one paragraph of plain text) or from a list of nodes."""
    if isinstance(value, str):
        return nodes.entry("", nodes.paragraph(text=value))
    return nodes.entry("", *value)


def _table(header, rows, widths, given: bool = False):
    """A docutils table; each cell a string or a list of body nodes. ``given``: the HTML writer
    honours the relative ``widths`` (else the browser sizes the columns)."""
    table = nodes.table(classes=["colwidths-given"] if given else [])
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)
    head = nodes.thead()
    group += head
    row = nodes.row()
    for cell in header:
        row += _cell(cell)
    head += row
    body = nodes.tbody()
    group += body
    for values in rows:
        row = nodes.row()
        for cell in values:
            row += _cell(cell)
        body += row
    return table


_INLINE = re.compile(r"`([^`]+)`|\*\*(.+?)\*\*")


def inline_nodes(text: str) -> list[nodes.Node]:
    """The inline Markdown of a cell as docutils nodes: ```code``` as literals, ``**bold**`` as
    strong; everything else as plain text."""
    out, at = [], 0
    for m in _INLINE.finditer(text or ""):
        if m.start() > at:
            out.append(nodes.Text(text[at:m.start()]))
        out.append(nodes.literal(m.group(1), m.group(1)) if m.group(1) is not None
                   else nodes.strong(m.group(2), m.group(2)))
        at = m.end()
    if at < len(text or ""):
        out.append(nodes.Text(text[at:]))
    return out


def _para(text: str, classes=()) -> nodes.paragraph:
    return nodes.paragraph("", "", *inline_nodes(text), classes=list(classes))


def verdict_badge(verdict: str, text: str | None = None) -> nodes.inline:
    """A verdict as a word on its colour (:data:`companion.forest.VERDICT_COLOURS`, by the classes
    ``companion-verdict companion-verdict-<verdict>`` of ``book/_static/companion.css``): the word
    itself carries the verdict, so that it reads without colour too."""
    word = text if text is not None else verdict
    slug = re.sub(r"[^a-z]+", "-", verdict.lower()).strip("-") or "none"
    return nodes.inline(word, word, classes=["companion-verdict", f"companion-verdict-{slug}"])


def _small(text: str, classes=()) -> nodes.inline:
    """Inline Markdown in small type (``companion-small``)."""
    return nodes.inline("", "", *inline_nodes(text), classes=["companion-small", *classes])


def _field_list(fields) -> nodes.field_list:
    """A field list of ``(name, body)``: each body a string (one paragraph of inline Markdown) or a
    list of body nodes."""
    out = nodes.field_list(classes=["companion-fields"])
    for name, body in fields:
        body = [_para(body)] if isinstance(body, str) else list(body)
        out += nodes.field("", nodes.field_name(name, name), nodes.field_body("", *body))
    return out


def _name_nodes(row) -> list[nodes.Node]:
    """A claim's name: its ``short`` words, else its key as code (``props_4_1_to_4_3``)."""
    short, key = row.get("short"), row.get("key", "")
    if short and short != key:
        return inline_nodes(short)
    return [nodes.literal(key, key)]
