"""The book extension's pure parts, on hand-made rows: the forest plot, the comparison table and
the scale-to-decide lines (the package ``book/_ext/companion/``, imported by path; no Sphinx build)."""

import math
import sys
from pathlib import Path

import pytest
from docutils import nodes
from matplotlib.colors import to_hex

from thesislib.stats import Comparison, runs_to_decide

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book" / "_ext"))
import companion  # noqa: E402


def comparison(effect, low, high, verdict, n=5, delta=None, thesis=None):
    return Comparison(effect, low, high, n, 40, verdict, "jackknife", 0.95, delta, thesis, 4.0)


def row(key, chapter, verdict_of, unit="F1", delta=0.02, thesis=None, full=None, secondary=None, **extra):
    c = verdict_of
    r = {"key": key, "notebook": "03_relationship_models", "chapter": chapter, "kind": "reproduction",
         "where": "§3.6, Fig 3.9", "claim": "The graph network beats the `vmrn` baseline in **every** family",
         "thesis": "F1 0.62 vs 0.55", "ours": "`bin`: 0.41 vs 0.38",
         "ours_full": "—" if full is None else "0.50 vs 0.45", "verdict": c.verdict if c else "no results file",
         "primary": c, "primary_full": full, "unit": unit, "smallest_effect": delta,
         "smallest_effect_reason": "a tenth of the thesis's gap", "thesis_effect": thesis,
         "thesis_effect_reason": "Fig 3.9: 0.62 − 0.55" if thesis else "the thesis gives no number",
         "runs_to_decide": None if c is None else runs_to_decide(c, delta), "secondary": secondary or {}}
    r.update(extra)
    return r


ROWS = [
    row("agrees_row", "Chapter 3", comparison(0.03, 0.012, 0.05, "agrees"), thesis=0.07,
        secondary={"cycles": comparison(0.02, -0.05, 0.09, "inconclusive"),
                   "fragments": comparison(0.04, 0.01, 0.07, "agrees")}),
    row("smaller_row", "Chapter 3", comparison(0.2, 0.15, 0.25, "smaller"), delta=0.05, thesis=0.4),
    row("one_run_row", "Chapter 3", comparison(0.05, -math.inf, math.inf, "inconclusive", n=1),
        unit="success rate", delta=0.05),
    row("differs_row", "Chapter 4", comparison(-0.5, -0.9, -0.1, "differs"), unit="points", delta=0.3, thesis=1.0),
    row("negligible_row", "Chapter 4", comparison(0.01, -0.04, 0.06, "negligible"), unit="m", delta=0.1),
    row("no_results_row", "Chapter 4", None, unit="m", delta=0.1),
    {"key": "design_row", "notebook": "02_bin_scenes", "chapter": "Chapter 3", "kind": "design", "where": "§3.2",
     "claim": "Our scenes hold 2-cycles", "thesis": "—", "ours": "12 of 40", "ours_full": "—", "verdict": "holds",
     "primary": None, "primary_full": None, "unit": None, "smallest_effect": None, "smallest_effect_reason": "",
     "thesis_effect": None, "thesis_effect_reason": "", "runs_to_decide": None, "secondary": {}},
]


def by_gid(fig, prefix):
    return {a.get_gid().split(":", 1)[1]: a for ax in fig.axes for a in ax.get_children()
            if isinstance(a.get_gid(), str) and a.get_gid().startswith(prefix)}


def test_forest_plot_draws_one_line_per_comparative_claim_coloured_by_verdict():
    fig = companion.forest_figure(ROWS)
    lines = by_gid(fig, "interval:")
    plotted = [r for r in ROWS if r["primary"] is not None]
    assert set(lines) == {r["key"] for r in plotted}  # one line each, none for rows without a comparison
    for r in plotted:
        assert to_hex(lines[r["key"]].get_color()) == companion.VERDICT_COLOURS[r["primary"].verdict].lower()
    assert len(set(companion.VERDICT_COLOURS[v] for v in ("agrees", "smaller", "negligible", "differs",
                                                          "inconclusive"))) == 5
    # each claim on its own scale: the effect divided by δ
    effects = by_gid(fig, "effect:")
    assert effects["smaller_row"].get_xdata()[0] == pytest.approx(0.2 / 0.05)
    assert effects["differs_row"].get_xdata()[0] == pytest.approx(-0.5 / 0.3)
    # the verdict is written on each line, with the numbers in the claim's unit
    texts = by_gid(fig, "verdict:")
    assert texts["agrees_row"].get_text().startswith("agrees") and "F1" in texts["agrees_row"].get_text()
    assert "success rate" in texts["one_run_row"].get_text() and "−∞" in texts["one_run_row"].get_text()


def test_forest_plot_marks_delta_and_thesis_effect_and_unbounded_ends():
    fig = companion.forest_figure(ROWS)
    thesis = by_gid(fig, "thesis:")
    assert set(thesis) == {"agrees_row", "smaller_row", "differs_row"}  # where Δ is given
    assert thesis["agrees_row"].get_xdata()[0] == pytest.approx(0.07 / 0.02)
    band = [a for a in fig.axes[0].get_children() if a.get_gid() == "delta-band"]
    assert len(band) == 1
    x0, width = band[0].get_x(), band[0].get_width()  # a Rectangle
    assert x0 == pytest.approx(-1) and x0 + width == pytest.approx(1)  # ±δ is ±1 on every claim's scale
    assert "δ" in fig.axes[0].get_xlabel()
    arrows = [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == "arrow:one_run_row"]
    assert len(arrows) == 2  # both ends unbounded
    assert not [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == "arrow:agrees_row"]
    assert fig.get_facecolor()[3] == 1  # opaque
    alt = companion.forest_alt_text(ROWS)
    assert "agrees_row agrees" in alt and "Chapter 4:" in alt


def test_forest_plot_is_none_without_comparative_rows():
    assert companion.forest_figure([r for r in ROWS if r["primary"] is None]) is None


def test_table_renders_backticks_as_code_and_lists_delta_and_secondaries():
    table = companion.comparison_table(ROWS, "reproduction", "book")
    literals = [n.astext() for n in table.findall(nodes.literal)]
    assert "vmrn" in literals and "bin" in literals
    assert "every" in [n.astext() for n in table.findall(nodes.strong)]
    assert "`" not in table.astext()
    text = table.astext()
    assert "δ = 0.02 F1: a tenth of the thesis's gap" in text and "Δ = 0.07 F1: Fig 3.9: 0.62 − 0.55" in text
    assert "Δ: not stated: the thesis gives no number" in text
    assert "secondary (one family, Bonferroni: m = 2" in text and "cycles: +0.02 [−0.05, +0.09] F1 at 95 %, inconclusive" in text


def test_table_drops_the_full_column_when_no_row_has_full_results():
    header = lambda t: [e.astext() for e in next(t.findall(nodes.thead)).findall(nodes.entry)]
    table = companion.comparison_table(ROWS, "reproduction", "book")
    assert "Ours (full profile)" not in header(table) and len(header(table)) == 4
    with_full = ROWS + [row("full_row", "Chapter 4", comparison(0.1, 0.05, 0.15, "agrees"),
                            full=comparison(0.1, 0.07, 0.13, "agrees", n=10))]
    table = companion.comparison_table(with_full, "reproduction", "book")
    assert "Ours (full profile)" in header(table) and len(header(table)) == 5
    assert "full: +0.1 [+0.07, +0.13] F1, 10 runs per arm, 95 % interval: agrees" in table.astext()


def test_scale_to_decide_lines():
    lines = {line[0].split(" ")[0]: line for line in companion.scale_rows(ROWS)}
    assert set(lines) == {r["key"] for r in ROWS if r["primary"] is not None}
    assert lines["one_run_row"][1:] == ["1", "unbounded", "0.05 success rate", "cannot be said: one run"]
    agrees = lines["agrees_row"]
    assert agrees[1] == "5" and agrees[2] == "0.019 F1" and agrees[3] == "0.02 F1"
    expected = runs_to_decide(ROWS[0]["primary"], 0.02)
    assert agrees[4] == (f"{expected} (this scale suffices)" if expected <= 5 else str(expected))
    assert lines["differs_row"][4] == str(runs_to_decide(ROWS[3]["primary"], 0.3))


def test_inline_markdown():
    out = companion.inline_nodes("a `b` **c** d")
    assert [type(n).__name__ for n in out] == ["Text", "literal", "Text", "strong", "Text"]
    assert companion.inline_nodes("") == []


def test_scale_to_decide_reads_the_full_run_where_there_is_one():
    full = comparison(0.1, 0.09, 0.11, "agrees", n=10)  # half-width 0.01 < δ / 2: ten runs already suffice
    r = row("full_row", "Chapter 4", comparison(0.1, 0.0, 0.2, "inconclusive"), full=full, delta=0.03)
    r["runs_to_decide"] = runs_to_decide(full, 0.03)
    (line,) = companion.scale_rows([r])
    assert line[1] == "10 (full)" and line[2] == "0.01 F1"
    assert line[4] == f"{r['runs_to_decide']} (this scale suffices)"


def test_the_pages_use_the_directives():
    """The forest plot leads the comparison page (before its first table); each chapter page shows
    what scale would decide, from the rows rather than typed by hand."""
    page = (ROOT / "book" / "thesis_vs_reproduction.md").read_text()
    assert 0 <= page.index("```{forest-plot}") < page.index("```{thesis-comparison}")
    for n in (3, 4):
        assert f"```{{scale-to-decide}}\n:chapter: {n}\n```" in (ROOT / "book" / f"chapter{n}.md").read_text()
    registered = {}
    companion.setup(type("App", (), {"add_config_value": lambda *a: None, "connect": lambda *a, **k: None,
                                     "add_directive": lambda self, name, cls: registered.update({name: cls})})())
    assert registered["forest-plot"] is companion.ForestPlot
    assert registered["scale-to-decide"] is companion.ScaleToDecide
    assert set(companion.CHAPTER_DOCS) <= set(companion.RESULTS_DOCS)  # re-read after the notebooks ran


def test_the_book_reads_exactly_the_documents_of_its_toc(tmp_path):
    """Sphinx's own file search, with the exclude patterns of _config.yml, over a tree holding what
    make test, an editor or a user leave behind, finds the toc's documents and nothing else (the
    executed copies under .executed/ were once read and executed a second time)."""
    import shutil

    import yaml
    from sphinx.project import Project

    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    for path in [*ROOT.glob("book/*.md"), *ROOT.glob("book/*.rst"), *ROOT.glob("notebooks/*.ipynb"),
                 ROOT / "README.md", ROOT / "CONTRIBUTING.md"]:
        target = tmp_path / path.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(path, target)
    for left in (".executed/notebooks/01_graph_metrics.ipynb", "notebooks/.ipynb_checkpoints/x-checkpoint.ipynb",
                 "_build/smoke-src/book/intro.md", ".venv/lib/page.md", "data/binpicking/notes.md",
                 "results/README.md", ".hidden.md"):
        (tmp_path / left).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / left).write_text("{}" if left.endswith(".ipynb") else "# left behind\n")
    found = Project(str(tmp_path), {".md": "md", ".rst": "rst", ".ipynb": "ipynb"}).discover(config["exclude_patterns"])
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    listed = {toc["root"]} | {entry["file"] for part in toc["parts"] for chapter in part["chapters"]
                              for entry in [chapter, *chapter.get("sections", [])]}
    assert companion.extra_documents(found, listed) == []
    assert set(found) == listed
    assert companion.extra_documents({"a", "b"}, {"a"}) == ["b"]
