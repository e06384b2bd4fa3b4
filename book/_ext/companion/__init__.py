"""Sphinx extension of the companion book (``companion``, loaded from ``book/_ext`` by
``_config.yml``'s ``local_extensions``). Its modules, one idea each:

- :mod:`companion.cache` -- **a cache that never serves old results.** The notebooks' execution
  cache is keyed by the content of every file of ``thesislib`` and by the run profile: changing
  either selects a new cache folder (so every notebook re-executes) and a new config value (so
  Sphinx re-reads every page). Old cache folders are removed.
- :mod:`companion.documents` -- which documents are read: exactly those of ``_toc.yml``, and the
  pages that read the results files last, in every build.
- :mod:`companion.tables` -- docutils tables and the cells' inline Markdown.
- :mod:`companion.rows` -- this build's claims' rows and their numbers as the pages write them.
- :mod:`companion.comparison` -- **the thesis-vs-reproduction table** (directive
  ``thesis-comparison``), generated from the results files at build time, after every notebook has
  run: one row per claim, the cells' inline Markdown rendered, δ, Δ, the effect with its interval,
  the verdict and the claim's secondary comparisons in one compact column.
- :mod:`companion.forest` -- **the forest plot** (directive ``forest-plot``) that leads that page:
  every comparative claim's effect and interval in units of its δ, coloured by verdict
  (:func:`forest_figure`, a pure function of the rows).
- :mod:`companion.scale` -- **what scale would decide** (directive ``scale-to-decide``, option
  ``:chapter:`` or ``:notebooks:``): each comparative claim's runs per arm, half-width, δ and the
  runs per arm that would bring the half-width below δ/2.
- :mod:`companion.notebook_tables` -- **the profile tables** of the notebooks (directive
  ``profile-table``), from ``thesislib.profiles``; **the run times** (directives ``run-times`` and
  ``run-time``): each notebook's ``elapsed_s`` in this build and in its committed full run, from
  the results files' provenance.
- :mod:`companion.api` -- **the API reference** (directive ``thesislib-api``): every module of
  ``thesislib``, by autodoc.
"""

from __future__ import annotations

from .api import ThesislibApi
from .cache import code_hash, on_config_inited
from .comparison import DeclaredWhen, ThesisComparison, comparison_table
from .documents import (CHAPTER_DOCS, COMPARISON_DOC, REPRODUCE_DOC, RESULTS_DOCS, extra_documents,
                        on_env_before_read_docs, on_env_get_outdated)
from .forest import AXIS_CAP, GENERATED, VERDICT_COLOURS, ForestPlot, forest_alt_text, forest_figure
from .notebook_tables import ProfileTable, RunTime, RunTimes, _duration, _run_cell  # noqa: F401 (the tests read them)
from .scale import ScaleToDecide, scale_rows
from .tables import inline_nodes

__all__ = ["AXIS_CAP", "CHAPTER_DOCS", "COMPARISON_DOC", "GENERATED", "REPRODUCE_DOC", "RESULTS_DOCS",
           "VERDICT_COLOURS", "ForestPlot", "ProfileTable", "RunTime", "RunTimes", "ScaleToDecide",
           "ThesisComparison", "ThesislibApi", "code_hash", "comparison_table", "extra_documents", "forest_alt_text",
           "forest_figure", "inline_nodes", "on_config_inited", "on_env_before_read_docs", "on_env_get_outdated",
           "scale_rows", "setup"]


def setup(app):
    app.add_config_value("companion_code_hash", "", "env")
    app.connect("config-inited", on_config_inited, priority=900)
    app.connect("env-get-outdated", on_env_get_outdated)
    app.connect("env-before-read-docs", on_env_before_read_docs)
    app.add_directive("thesis-comparison", ThesisComparison)
    app.add_directive("declared-when", DeclaredWhen)
    app.add_directive("forest-plot", ForestPlot)
    app.add_directive("scale-to-decide", ScaleToDecide)
    app.add_directive("profile-table", ProfileTable)
    app.add_directive("thesislib-api", ThesislibApi)
    app.add_directive("run-times", RunTimes)
    app.add_directive("run-time", RunTime)
    return {"version": "0.1", "parallel_read_safe": False, "parallel_write_safe": True}
