"""The chapter objects' declarations: Param and Claim by keyword, one-line helps, a claim's notebook
bound by its chapter, and the thesis chapter declared on each Chapter."""

import dataclasses

import pytest

from thesislib.claims import Claim, all_claims, comparison_rows
from thesislib.profiles import HELP_WIDTH, THESIS_CHAPTERS, Chapter, Param, chapters


def _param(**changes):
    return Param(changes.pop("kind", int), **{"smoke": 1, "book": 2, "full": 3, "help": "a count", **changes})


def _claim(**changes):
    return Claim(**{"key": "k", "where": "§1", "statement": "s", "thesis": "t", **changes})


def _chapter(**changes):
    return Chapter(**{"notebook": "42_example", "title": "t", "params": {"n": _param()}, "metrics": {},
                      "thesis_chapter": 3, **changes})


def test_param_takes_its_type_then_keywords_only():
    param = Param(int, smoke=16, book=240, full=5000, help="scenes per family", low=8)
    assert param.kind is int and param.default("book") == 240 and param.check("n", 12) == 12
    with pytest.raises(TypeError):
        Param(int, 16, 240, 5000, "scenes per family")
    with pytest.raises(TypeError):
        Param(int, 16, book=240, full=5000, help="scenes per family")


@pytest.mark.parametrize("kind", ["int", "float", list, bool, None])
def test_param_refuses_a_kind_that_is_not_int_float_or_str(kind):
    with pytest.raises(TypeError, match=r"kind must be one of int, float, str"):
        _param(kind=kind)


def test_param_kinds_check_as_before():
    assert _param(kind=float, low=0.0, high=1.0).check("x", 0.5) == 0.5
    with pytest.raises(ValueError, match="x must be"):
        _param(kind=float, low=0.0, high=1.0).check("x", 2.0)
    assert _param(kind=int, optional=True).check("x", None) is None
    choice = _param(kind=str, smoke="a", book="a", full="b", choices=("a", "b"))
    assert choice.check("x", "b") == "b"
    with pytest.raises(ValueError, match="x must be one of a, b"):
        choice.check("x", "c")


def test_parameters_cell_writes_the_type_by_name():
    cell = _chapter(params={"n": _param(), "rate": _param(kind=float, optional=True, help="a rate (None: off)"),
                            "name": _param(kind=str, smoke="a", book="a", full="a", help="a name")}).parameters_cell()
    assert "n: Optional[int] = None  # a count; None: the profile's default" in cell
    assert "rate: Optional[float] = None  # a rate (None: off)\n" in cell
    assert "name: Optional[str] = None  # a name; None: the profile's default" in cell


@pytest.mark.parametrize("help", ["x" * (HELP_WIDTH + 1), "two\nlines", "", "   "])
def test_param_refuses_a_help_that_is_not_one_short_line(help):
    with pytest.raises(ValueError, match="help must be one line"):
        _param(help=help)
    assert _param(help="x" * HELP_WIDTH).help == "x" * HELP_WIDTH


def test_param_refuses_a_help_that_papermill_cannot_read():
    with pytest.raises(ValueError, match="help may not contain '='"):
        _param(help="angle = the true angle")


def test_every_parameter_of_every_chapter_has_a_one_line_help():
    found = 0
    for notebook, ch in chapters().items():
        for name, param in ch.params.items():
            found += 1
            assert isinstance(param.kind, type) and param.kind in (int, float, str), (notebook, name)
            assert param.help.strip() and "\n" not in param.help and "=" not in param.help, (notebook, name)
            assert len(param.help) <= HELP_WIDTH == 90, f"{notebook} {name}: {len(param.help)} characters"
    assert found > 100  # every chapter's parameters were seen


def test_claim_is_keyword_only():
    with pytest.raises(TypeError):
        Claim("k", "§1", "s", "t")
    with pytest.raises(TypeError):
        Claim("k", where="§1", statement="s", thesis="t")
    assert _claim().notebook == ""  # left for its chapter to bind


def test_a_chapter_binds_its_notebook_to_its_claims():
    ch = _chapter(claims=(_claim(key="a"), _claim(key="b", notebook="42_example"),
                          _claim(key="c", notebook="42_example-other_data")))
    assert [c.notebook for c in ch.claims] == ["42_example", "42_example", "42_example-other_data"]
    assert isinstance(ch.claims, tuple) and ch.claim("a").key == "a"
    assert _chapter(notebook="43_other", claims=(_claim(),)).claims[0].notebook == "43_other"


@pytest.mark.parametrize("named", ["03_relationship_models", "42_example_more", "42_example-", "42"])
def test_a_chapter_refuses_a_claim_naming_another_notebook(named):
    with pytest.raises(ValueError, match=rf"42_example: claim odd names notebook '{named}'"):
        _chapter(claims=(_claim(key="odd", notebook=named),))


def test_every_claim_of_the_chapters_is_measured_by_its_chapter_notebook():
    for notebook, ch in chapters().items():
        for claim in ch.claims:
            assert claim.notebook == notebook or claim.notebook.startswith(notebook + "-"), claim.key
    assert [c.notebook for c in all_claims() if c.key == "gn_beats_baseline_vmrd"] == ["03_relationship_models-vmrd"]


@pytest.mark.parametrize("given", [None, 0, 2, 5, "3", "Chapter 3", 3.0, True])
def test_a_chapter_without_a_valid_thesis_chapter_is_refused(given):
    with pytest.raises(ValueError, match=r"42_example: thesis_chapter must be .* one of 3, 4; got"):
        _chapter(thesis_chapter=given)
    with pytest.raises(ValueError, match="thesis_chapter"):
        Chapter(notebook="42_example", title="t", params={}, metrics={})


def test_every_chapter_declares_its_thesis_chapter():
    by_notebook = {n: ch.thesis_chapter for n, ch in chapters().items()}
    assert set(by_notebook.values()) <= set(THESIS_CHAPTERS)
    assert {n[:2] for n, c in by_notebook.items() if c == 3} == {"01", "02", "03", "09"}
    assert {n[:2] for n, c in by_notebook.items() if c == 4} == {"04", "05", "06", "07", "08"}
    assert chapters()["04_projection_invariance"].thesis_chapter_name == "Chapter 4"


def test_comparison_rows_carry_their_chapter_objects_thesis_chapter(monkeypatch):
    import thesislib.claims

    rows = comparison_rows({}, {})
    assert {r["notebook"][:2]: r["chapter"] for r in rows} == {
        "01": "Chapter 3", "02": "Chapter 3", "03": "Chapter 3", "09": "Chapter 3", "04": "Chapter 4",
        "05": "Chapter 4", "06": "Chapter 4", "07": "Chapter 4", "08": "Chapter 4"}
    # the row reads the chapter object, not the notebook's number: move notebook 01 to Chapter 4
    moved = {n: dataclasses.replace(ch, thesis_chapter=4) if n == "01_graph_metrics" else ch
             for n, ch in chapters().items()}
    monkeypatch.setattr(thesislib.claims, "chapters", lambda: moved)
    rows = comparison_rows({}, {})
    assert {r["chapter"] for r in rows if r["notebook"] == "01_graph_metrics"} == {"Chapter 4"}
    assert {r["chapter"] for r in rows if r["notebook"] == "02_bin_scenes"} == {"Chapter 3"}


def test_the_parameters_cell_leaves_the_seed_to_the_profiles_block():
    from thesislib.profiles import SEED_BLOCKS, resolve_scope
    from thesislib.results import custom_changes

    cell = _chapter().parameters_cell()
    assert "seed: Optional[int] = None  # base random seed; run k uses seed + k; None: the profile's block" in cell
    assert SEED_BLOCKS["smoke"] == SEED_BLOCKS["book"] == 0 < SEED_BLOCKS["full"]  # book's results unchanged
    scope = lambda profile, seed: {"profile": profile, "seed": seed, "results_dir": "results", "device": "auto",
                                   **{name: None for name in chapters()["01_graph_metrics"].params}}
    for profile, block in SEED_BLOCKS.items():
        params = resolve_scope("01_graph_metrics", scope(profile, None))
        assert params["seed"] == block and custom_changes("01_graph_metrics", params) == {}
    # a full run at book's seed is a custom run; so is any seed but the block
    full_at_zero = resolve_scope("01_graph_metrics", scope("full", 0))
    assert custom_changes("01_graph_metrics", full_at_zero) == {"seed": 0}
    assert custom_changes("01_graph_metrics", resolve_scope("01_graph_metrics", scope("book", 3))) == {"seed": 3}
    with pytest.raises(ValueError, match=r"seed must be below 2\*\*32"):
        resolve_scope("01_graph_metrics", scope("book", 2 ** 32))


def test_a_claims_revisions_and_rule_are_checked():
    from thesislib.claims import Declaration

    declared = dict(measured="A − B, test F1", comparator="B", revised_in="abc1234", reason="why")
    with pytest.raises(ValueError, match="smallest_effect needs its reason"):
        Declaration(**declared, smallest_effect=0.05)
    with pytest.raises(ValueError, match="one line"):
        Declaration(**{**declared, "reason": ""})
    primary = lambda m: None
    comparative = dict(primary=primary, smallest_effect=0.1, smallest_effect_reason="r")
    with pytest.raises(ValueError, match="revisions must be a tuple of Declaration"):
        _claim(**comparative, revisions=[Declaration(**declared)])
    with pytest.raises(ValueError, match="revisions are of a primary comparison"):
        _claim(revisions=(Declaration(**declared),))
    claim = _claim(**comparative, revisions=(Declaration(**declared), Declaration(**{**declared, "revised_in": "issue 45"})))
    assert claim.revised_in == "issue 45" and _claim(**comparative).revised_in is None
    assert Declaration(**declared).described() == "A − B, test F1, no δ"
