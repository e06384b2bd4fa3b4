"""The API reference (directive ``thesislib-api``): every module of ``thesislib``, by autodoc."""

from __future__ import annotations

from docutils import nodes
from docutils.parsers.rst import Directive


class ThesislibApi(Directive):
    """Every module of ``thesislib``, found by walking the package, each as a section with its
    ``automodule`` documentation: a new module is on the page without editing it."""

    has_content = False

    def run(self):
        import pkgutil

        from docutils.statemachine import StringList
        from sphinx.util.nodes import nested_parse_with_titles

        import thesislib

        names = ["thesislib", *sorted(m.name for m in pkgutil.walk_packages(thesislib.__path__, "thesislib."))]
        lines = []
        for name in names:
            lines += [f"``{name}``", "-" * (len(name) + 4), "", f".. automodule:: {name}", "   :members:", ""]
        holder = nodes.section()
        holder.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source="thesislib-api"), holder)
        return holder.children
