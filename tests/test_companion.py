"""The book extension's pure parts, on hand-made rows: the forest plot, the comparison page's
overview and claim blocks, and the scale-to-decide lines (the package ``book/_ext/companion/``,
imported by path; no Sphinx build)."""

import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import pytest
from docutils import nodes
from matplotlib.colors import to_hex

from thesislib.stats import NEVER, Comparison, power_at_delta, runs_to_decide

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


FULL_ONLY = row("full_only", "Chapter 4", None, full=comparison(0.1, 0.07, 0.13, "agrees", n=10))
BOTH = row("both", "Chapter 4", comparison(0.1, 0.0, 0.2, "inconclusive"), full=comparison(0.1, 0.07, 0.13, "agrees", n=10))


def test_forest_plot_draws_rows_with_only_a_full_comparison():
    """A row whose notebook has a committed full run but no result in this build: it once raised
    AttributeError (``r["primary"].verdict`` of None)."""
    fig = companion.forest_figure([FULL_ONLY], "book")
    assert set(by_gid(fig, "interval-full:")) == {"full_only"} and not by_gid(fig, "interval:")
    (effect,) = by_gid(fig, "effect-full:").values()
    assert effect.get_marker() == companion.MARKERS["full"] == "s"
    assert to_hex(effect.get_color()) == companion.VERDICT_COLOURS["agrees"].lower()
    assert "full_only agrees" in companion.forest_alt_text([FULL_ONLY], "book")
    fig = companion.forest_figure([FULL_ONLY, dict(FULL_ONLY, key="exploratory_full",
                                                   primary_full=comparison(0.1, 0.0, 0.2, "exploratory", n=1))])
    assert "exploratory" in [t.get_text() for t in fig.legends[0].get_texts()]


def test_forest_plot_draws_both_readings_apart_without_colour():
    fig = companion.forest_figure(ROWS + [FULL_ONLY, BOTH], "book")
    build, full = by_gid(fig, "effect:")["both"], by_gid(fig, "effect-full:")["both"]
    assert build.get_marker() == "o" and full.get_marker() == "s"  # circle: development; square: confirmatory
    assert build.get_ydata()[0] < full.get_ydata()[0]  # offset, both on the claim's line
    assert to_hex(build.get_color()) == companion.VERDICT_COLOURS["inconclusive"].lower()
    assert to_hex(full.get_color()) == companion.VERDICT_COLOURS["agrees"].lower()
    text = by_gid(fig, "verdict:")["both"].get_text()
    assert "development: inconclusive" in text and "confirmatory: agrees" in text
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "development (book profile), this build" in labels and "confirmatory (full profile), committed" in labels
    assert "confirmatory agrees" in companion.forest_alt_text([BOTH], "book")


def test_forest_caption_names_the_profiles_it_plots():
    build_only = companion.forest_caption(ROWS, "smoke")
    assert build_only.startswith("Every comparative claim at the smoke profile of this build (smoke test): ")
    assert "full profile" not in build_only
    full_only = companion.forest_caption([FULL_ONLY], "book")
    assert full_only.startswith("Every comparative claim at the full profile (confirmatory") and "this build" not in full_only
    both = companion.forest_caption([ROWS[0], BOTH], "book")
    assert "the book profile of this build (development), circles" in both and "full profile" in both
    assert "squares" in both


def test_a_count_of_wins_counts_verdicts_not_intervals_above_zero():
    """A claim judged on its size alone (or with Δ) can have L > 0 and another verdict: the count of
    "wins" is the count of *agrees*."""
    by_size = row("by_size", "Chapter 3", comparison(0.03, 0.01, 0.05, "inconclusive"), delta=0.02,
                  direction_by_construction=True)  # L > 0 but not L > δ
    rows = ROWS + [by_size, BOTH]
    counts = companion.verdict_counts(rows)
    decisive = [r["primary_full"] or r["primary"] for r in rows if (r["primary_full"] or r["primary"]) is not None]
    assert counts["agrees"] == sum(c.verdict == "agrees" for c in decisive) == 2
    assert sum(c.low > 0 for c in decisive) > counts["agrees"]
    assert "2 agrees" in companion.forest_caption(rows, "book")


def test_forest_plot_is_none_without_comparative_rows():
    assert companion.forest_figure([r for r in ROWS if r["primary"] is None]) is None


def blocks_of(rows, profile="book"):
    overview, *blocks = companion.comparison_blocks(rows, "reproduction", profile)
    return overview, {b["ids"][0].removeprefix("claim-"): b for b in blocks}


def dropdown_of(block):
    (dropdown,) = [n for n in block.findall(nodes.container) if n.get("design_component") == "dropdown"]
    return dropdown


def visible_text(block):
    """A block's text outside its dropdown."""
    dropdown = dropdown_of(block)
    return "\n".join(n.astext() for n in block.children if n is not dropdown)


def field(block, name):
    """The text of the block's field ``name``."""
    (body,) = [f[1].astext() for f in block.findall(nodes.field) if f[0].astext() == name]
    return body


def test_blocks_render_backticks_as_code_and_fold_delta_and_secondaries():
    _, blocks = blocks_of(ROWS)
    block = blocks["agrees-row"]
    literals = [n.astext() for n in block.findall(nodes.literal)]
    assert "vmrn" in literals and "bin" in literals
    assert "every" in [n.astext() for n in block.findall(nodes.strong)]
    assert "`" not in block.astext()
    assert field(block, "Thesis") == "F1 0.62 vs 0.55" and field(block, "Ours, development (book profile)") == "bin: 0.41 vs 0.38"
    assert "§3.6, Fig 3.9 · 03_relationship_models" in visible_text(block)
    # the verdict as its word, on its colour's class, with the effect and interval
    (badge,) = [n for n in block.findall(nodes.inline) if "companion-verdict" in n["classes"]]
    assert badge.astext() == "agrees" and "companion-verdict-agrees" in badge["classes"]
    assert field(block, "Verdict").startswith("agrees +0.03 [+0.012, +0.05] F1, 5 runs per arm, 95 % interval")
    assert "companion-claim-agrees" in block["classes"]
    # δ, Δ and the secondary family in a closed dropdown, not in the visible block
    dropdown = dropdown_of(block)
    assert dropdown["opened"] is False and isinstance(dropdown[0], nodes.rubric)
    assert dropdown[0].astext() == "Details: δ and Δ, secondary family (m = 2)"
    text = dropdown.astext()
    assert "δ = 0.02 F1: a tenth of the thesis's gap" in text and "Δ = 0.07 F1: Fig 3.9: 0.62 − 0.55" in text
    assert "secondary (one family, Bonferroni: m = 2" in text and "cycles: +0.02 [−0.05, +0.09] F1 at 95 %, inconclusive" in text
    assert "a tenth of the thesis's gap" not in visible_text(block)
    assert "Δ: not stated: the thesis gives no number" in dropdown_of(blocks["negligible-row"]).astext()
    # a row without results, and a design row, say so; neither has power or runs to decide
    assert field(blocks["no-results-row"], "Verdict") == "no results file"
    assert field(blocks["design-row"], "Check") == "holds"  # a design row checks our setup
    assert not [f for f in blocks["design-row"].findall(nodes.field) if f[0].astext() == "Power at δ"]
    assert not [n for n in blocks["design-row"].findall(nodes.container) if n.get("design_component")]


def test_the_overview_has_short_cells_linked_to_the_blocks():
    overview, blocks = blocks_of(ROWS)
    header = [e.astext() for e in next(overview.findall(nodes.thead)).findall(nodes.entry)]
    assert header == ["Claim", "Verdict", "Effect [95 % interval]"]
    body = [[e.astext() for e in r.findall(nodes.entry)] for r in next(overview.findall(nodes.tbody)).findall(nodes.row)]
    assert len(body) == len(ROWS) and all(len(cell) <= 45 for line in body for cell in line)
    assert body[0] == ["agrees_row\n\n§3.6, Fig 3.9", "agrees", "+0.03 [+0.012, +0.05] F1\n\ndevelopment"]
    assert body[5][1:] == ["no results file", "—"] and body[6][1:] == ["holds", "—"]
    links = {r["refid"] for r in overview.findall(nodes.reference)}
    assert links == {b["ids"][0] for b in blocks.values()}


def test_the_overview_words_design_checks_briefly_and_drops_an_empty_effect_column():
    design = [dict(ROWS[6], key=k, verdict=v) for k, v in (
        ("labelled", "`bin`: exploratory (effect +0.274 F1, 95 % interval [+0.097, +0.450], 1 run); `table`: "
                     "exploratory (effect +0.344 F1, 1 run)"),
        ("fails", "does not hold: the ratio is 1.1–1.9 here against the thesis's 3.3–3.8"),
        ("old", "provisional: holds (2-cycles occur)"))]
    overview = companion.overview_table(design, "design", "book")
    header = [e.astext() for e in next(overview.findall(nodes.thead)).findall(nodes.entry)]
    assert header == ["Claim", "Check"]  # no comparison: no column of dashes
    cells = [[e.astext() for e in r.findall(nodes.entry)][1] for r in next(overview.findall(nodes.tbody)).findall(nodes.row)]
    assert cells == ["bin: exploratory; table: exploratory", "does not hold", "holds provisional"]
    one_run = blocks_of(ROWS)[1]["one-run-row"]
    assert "+0.05 [−∞, +∞] success rate, 1 run per arm" in field(one_run, "Verdict")
    exploratory = dict(ROWS[0], key="exploratory_family", secondary={"x": comparison(0.1, 0.0, 0.2, "exploratory", n=1)})
    assert companion.blocks.details_title(exploratory) == "Details: δ and Δ, secondary comparisons (exploratory)"


def test_rows_with_only_a_full_comparison_give_the_blocks_and_overview_its_reading():
    full = comparison(0.1, 0.07, 0.13, "agrees", n=10)
    r = row("full_only", "Chapter 4", None, full=full, verdict="agrees")
    overview, blocks = blocks_of([r])
    block = blocks["full-only"]
    assert field(block, "Ours, confirmatory (full profile)") == "0.50 vs 0.45"
    assert field(block, "Verdict").startswith("agrees +0.1 [+0.07, +0.13] F1, 10 runs per arm")
    assert "confirmatory (full profile)" in field(block, "Verdict")
    assert field(block, "Power at δ") == f"{100 * power_at_delta(replace(full, smallest_effect=0.02)):.0f} % at 10 runs per arm"
    assert "+0.1 [+0.07, +0.13] F1\n\nconfirmatory" in overview.astext()
    # no full results: no full field
    assert not [f for f in blocks_of(ROWS)[1]["agrees-row"].findall(nodes.field) if "full" in f[0].astext()]


def test_both_readings_are_labelled_and_the_full_one_gives_the_verdict():
    r = row("both", "Chapter 4", comparison(0.1, 0.0, 0.2, "inconclusive"), full=comparison(0.1, 0.07, 0.13, "agrees", n=10))
    _, blocks = blocks_of([r], "book")
    text = field(blocks["both"], "Verdict")
    assert text.index("inconclusive") < text.index("agrees")
    assert "development (book profile)" in text and "confirmatory (full profile), gives the verdict" in text
    assert field(blocks["both"], "Power at δ").startswith("development (book profile): ")
    assert "\nconfirmatory (full profile): " in field(blocks["both"], "Runs to decide")
    assert "companion-claim-agrees" in blocks["both"]["classes"]


def test_power_and_runs_to_decide_cells_including_never():
    c = ROWS[0]["primary"]
    _, blocks = blocks_of(ROWS)
    expected = power_at_delta(replace(c, smallest_effect=0.02))
    assert field(blocks["agrees-row"], "Power at δ") == f"{100 * expected:.0f} % at 5 runs per arm"
    runs = runs_to_decide(c, 0.02)
    assert field(blocks["agrees-row"], "Runs to decide") == (
        f"{runs} runs per arm (this scale suffices)" if runs <= 5 else f"{runs} runs per arm")
    assert field(blocks["one-run-row"], "Power at δ") == "cannot be said: one run"
    assert field(blocks["one-run-row"], "Runs to decide") == "cannot be said: one run"
    # the test items' part alone keeps the half-width above δ/2: no number of runs decides
    items_bound = Comparison(0.03, -0.05, 0.11, 5, 40, "inconclusive", "jackknife", 0.95, 0.02, None, 30.0,
                             run_variance=1e-5, item_variance=1e-3, interaction_variance=1e-6)
    assert runs_to_decide(items_bound) == NEVER
    _, blocks = blocks_of([row("items_bound", "Chapter 3", items_bound)])
    assert field(blocks["items-bound"], "Runs to decide") == "no number of runs: only more test items"
    assert field(blocks["items-bound"], "Power at δ") == f"{100 * power_at_delta(items_bound):.0f} % at 5 runs per arm"


def test_a_revised_claims_block_says_post_hoc_and_each_earlier_verdict():
    from thesislib.claims import Declaration

    today, earlier = comparison(0.03, -0.01, 0.07, "inconclusive", delta=0.02), comparison(0.03, 0.005, 0.055, "agrees")
    first = Declaration(measured="GN − baseline, validation F1 (runs paired)", comparator="the baseline",
                        since="387860c", revised_in="242fa5d", reason="thresholds were chosen on validation")
    second = Declaration(measured="GN − baseline, test F1", comparator="the baseline", since="242fa5d",
                         revised_in="05e1f4e", reason="δ declared", primary=lambda m: m)
    r = row("revised", "Chapter 3", today, post_hoc="05e1f4e",
            earlier=[{"declaration": first, "primary": None, "primary_full": None, "decisive": None},
                     {"declaration": second, "primary": earlier, "primary_full": None, "decisive": earlier}])
    overview, blocks = blocks_of([r])
    block = blocks["revised"]
    assert "post hoc: revised at 05e1f4e (the earlier declarations' verdicts: under Details)" in field(block, "Verdict")
    assert "Post hoc. This claim was revised; today's declaration dates from 05e1f4e" in dropdown_of(block).astext()
    assert "post hoc" in overview.astext()
    dropdown = dropdown_of(block)
    assert dropdown[0].astext() == "Details: δ and Δ, earlier declarations (post hoc)"
    items = [i.astext() for i in next(dropdown.findall(nodes.bullet_list)).findall(nodes.list_item)]
    assert len(items) == 2
    assert items[0].startswith("As declared until 242fa5d (declared at 387860c, revised: thresholds were chosen on "
                               "validation): GN − baseline, validation F1 (runs paired), no δ; against the baseline.")
    assert "not a comparison the results files hold" in items[0]
    assert "As declared until 05e1f4e" in items[1]
    assert "Its verdict on the same data: agrees +0.03 [+0.005, +0.055] F1, 5 runs per arm" in items[1]
    assert "development (book profile)" in items[1]


def test_the_verdict_colours_of_the_page_are_the_forest_plots():
    import re

    css = (ROOT / "book" / "_static" / "companion.css").read_text()
    for verdict, colour in companion.VERDICT_COLOURS.items():
        (rule,) = re.findall(rf"\.companion-verdict-{verdict} {{([^}}]*)}}", css)
        assert f"background: {colour}" in rule
        assert re.search(rf"div\.companion-claim-{verdict} {{ border-left-color: {colour}; }}", css)
    badge = companion.verdict_badge("smaller")
    assert badge.astext() == "smaller" and badge["classes"] == ["companion-verdict", "companion-verdict-smaller"]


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
                                     "add_css_file": lambda *a: None,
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


def test_a_notebook_not_executed_by_the_tool_or_at_another_profile_stops_the_build(tmp_path, monkeypatch):
    from sphinx.errors import ExtensionError

    def notebook(name, stamp):
        path = tmp_path / f"{name}.ipynb"
        metadata = {"kernelspec": {"name": "python3"}} if stamp is None else {"thesislib": {"execution": stamp}}
        path.write_text(json.dumps({"cells": [], "metadata": metadata, "nbformat": 4, "nbformat_minor": 5}))
        return path

    bare = notebook("bare", None)
    smoke = notebook("smoke", {"key": "k", "profile": "smoke"})
    assert companion.execution_problem(bare, "book") == "was not executed by tools/execute_notebooks.py"
    assert companion.execution_problem(smoke, "book") == "was executed at smoke, and this build is at book"
    assert companion.execution_problem(smoke, "smoke") is None
    env = SimpleNamespace(doc2path=lambda doc: tmp_path / f"{doc}.ipynb" if doc != "page" else tmp_path / "page.md")
    monkeypatch.setattr(companion.executed, "_profile", lambda: "smoke")
    companion.check_executed(None, env, ["smoke", "page"])  # a rendered copy and a Markdown page pass
    with pytest.raises(ExtensionError, match="bare was not executed.*Build the book with make book"):
        companion.check_executed(None, env, ["smoke", "bare", "page"])
    # the committed notebooks carry no outputs and no stamp: a book built from them directly is refused
    assert companion.execution_problem(ROOT / "notebooks" / "01_graph_metrics.ipynb", "book") is not None
