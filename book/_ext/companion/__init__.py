"""Sphinx extension of the companion book (``companion``, loaded from ``book/_ext`` by
``_config.yml``'s ``local_extensions``). Its modules, one idea each:

- :mod:`companion.executed` -- **the book renders what was executed before it.** Every notebook is
  executed by ``tools/execute_notebooks.py`` into ``.executed/<profile>/`` and stamped; a notebook
  without the stamp, or stamped at another profile than this build's, stops the build. A config
  value keyed by every file of ``thesislib`` and the profile makes Sphinx re-read every page when
  either changes.
- :mod:`companion.documents` -- which documents are read: exactly those of ``_toc.yml``, and the
  pages that read the results files in every build.
- :mod:`companion.tables` -- docutils tables and the cells' inline Markdown.
- :mod:`companion.rows` -- this build's claims' rows and their numbers as the pages write them.
- :mod:`companion.comparison` -- **the thesis-vs-reproduction claims** (directive
  ``thesis-comparison``), generated from the results files at build time, after every notebook has
  run: a compact overview table (claim, verdict word, effect [interval]), then one block per claim
  (:mod:`companion.blocks`): statement, the thesis's figure, ours at each profile (development at
  ``book``, confirmatory at ``full``), the verdict as a coloured word with its effect and interval,
  each seed's paired difference and any failed run (:mod:`companion.seeds`: a strip of dots with its
  values in words; from six paired seeds on, the exact sign-flip p beside the interval, and a
  sentence where the two disagree), the power at δ and the runs per arm to decide; δ, Δ, the
  secondary family and the claim's revisions folded in a dropdown (sphinx-design's). The colours
  and the blocks' layout are ``book/_static/companion.css``, which :func:`setup` adds to the HTML
  build.
- :mod:`companion.forest` -- **the forest plot** (directive ``forest-plot``) that leads that page:
  every comparative claim's effect and interval in units of its δ, coloured by verdict, this
  build's reading (circle) and the committed full run's (square), each seed a tick on its line
  (:func:`forest_figure`, a pure function of the rows); its caption names the profiles it plots
  (:func:`forest_caption`).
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

from pathlib import Path

from .api import ThesislibApi
from .blocks import claim_block, claim_id
from .executed import check_executed, code_hash, execution_problem, on_config_inited
from .comparison import DeclaredWhen, ThesisComparison, comparison_blocks, overview_table, comparison_table  # noqa: F401 (deprecated)
from .documents import (CHAPTER_DOCS, COMPARISON_DOC, REPRODUCE_DOC, RESULTS_DOCS, extra_documents,
                        on_env_before_read_docs, on_env_get_outdated)
from .forest import (AXIS_CAP, GENERATED, MARKERS, VERDICT_COLOURS, ForestPlot, forest_alt_text, forest_caption,
                     forest_figure, verdict_counts)
from .notebook_tables import ProfileTable, RunTime, RunTimes, _duration, _run_cell  # noqa: F401 (the tests read them)
from .scale import ScaleToDecide, scale_rows
from .tables import inline_nodes, verdict_badge

__all__ = ["AXIS_CAP", "CHAPTER_DOCS", "COMPARISON_DOC", "CSS_FILE", "GENERATED", "MARKERS", "REPRODUCE_DOC",
           "RESULTS_DOCS", "STATIC", "VERDICT_COLOURS", "ForestPlot", "ProfileTable", "RunTime", "RunTimes",
           "ScaleToDecide", "ThesisComparison", "ThesislibApi", "check_executed", "claim_block", "claim_id", "code_hash",
           "comparison_blocks", "execution_problem", "extra_documents", "forest_alt_text", "forest_caption", "forest_figure",
           "inline_nodes", "on_config_inited", "on_env_before_read_docs", "on_env_get_outdated", "overview_table",
           "scale_rows", "setup", "verdict_badge", "verdict_counts"]

STATIC = Path(__file__).resolve().parent.parent.parent / "_static"  # book/_static
CSS_FILE = "companion.css"  # the verdicts' colours (forest.VERDICT_COLOURS) and the claims' blocks


def _add_static(app, config):
    """Serve ``book/_static`` (the companion's stylesheet) with the HTML build."""
    config.html_static_path = [*config.html_static_path, str(STATIC)]


def setup(app):
    app.add_config_value("companion_code_hash", "", "env")
    app.connect("config-inited", on_config_inited, priority=900)
    app.connect("config-inited", _add_static)
    app.add_css_file(CSS_FILE)
    app.connect("env-get-outdated", on_env_get_outdated)
    app.connect("env-before-read-docs", on_env_before_read_docs)
    app.connect("env-before-read-docs", check_executed)
    app.add_directive("thesis-comparison", ThesisComparison)
    app.add_directive("declared-when", DeclaredWhen)
    app.add_directive("forest-plot", ForestPlot)
    app.add_directive("scale-to-decide", ScaleToDecide)
    app.add_directive("profile-table", ProfileTable)
    app.add_directive("thesislib-api", ThesislibApi)
    app.add_directive("run-times", RunTimes)
    app.add_directive("run-time", RunTime)
    return {"version": "0.1", "parallel_read_safe": False, "parallel_write_safe": True}
