"""Real results files against their chapters: every field of the schema is there and of its type,
nothing undeclared was written, and every claim reads its numbers from the file.

Without ``THESISLIB_RESULTS`` this runs notebooks 01 and 04 at ``smoke`` (seconds each) and checks
their files; ``make notebooks`` sets it to the folder that the notebooks' runs at smoke wrote
(tools/execute_notebooks.py),
so each chapter is checked against a file its notebook really made.
"""

import os
from pathlib import Path

import pytest

from thesislib.claims import STALE, all_claims, comparison_rows
from thesislib.profiles import chapters
from thesislib.results import load_results

ROOT = Path(__file__).resolve().parents[1]
QUICK = ("01_graph_metrics", "04_projection_invariance")


@pytest.fixture(scope="module")
def smoke_results(tmp_path_factory):
    given = os.environ.get("THESISLIB_RESULTS")
    if given:
        records = load_results(Path(given).parent, Path(given).name)
        assert set(records) >= set(chapters()), f"{given} lacks {sorted(set(chapters()) - set(records))}"
        return records
    import papermill

    out = tmp_path_factory.mktemp("results")
    for name in QUICK:
        papermill.execute_notebook(str(ROOT / "notebooks" / f"{name}.ipynb"), str(out / f"{name}.ipynb"),
                                   parameters={"profile": "smoke", "results_dir": str(out)},
                                   cwd=str(ROOT / "notebooks"), progress_bar=False)
    records = load_results(out, "smoke")
    assert set(records) == set(QUICK)
    return records


@pytest.mark.after_notebooks
def test_every_file_matches_its_chapters_schema(smoke_results):
    for name, record in smoke_results.items():
        chapter = chapters()[name.split("-")[0]]
        assert chapter.check_metrics(record["metrics"]) == [], name
        assert record["params"]["profile"] == "smoke"


@pytest.mark.after_notebooks
def test_every_claim_reads_its_numbers_from_a_real_file(smoke_results):
    rows = comparison_rows(smoke_results, {})
    shown = [r for r, c in zip(rows, [c for c in all_claims() if not c.optional]) if c.notebook in smoke_results]
    assert len(shown) == sum(c.notebook in smoke_results for c in all_claims() if not c.optional) > 0
    for row in shown:
        assert row["ours"] not in ("—", STALE) and row["verdict"] not in ("—", STALE), row
        assert not row["verdict"].startswith("no results file"), row


def test_a_claim_that_reads_an_undeclared_field_fails():
    chapter = chapters()["01_graph_metrics"]
    view = chapter.view({"labelling_counts": {}})
    with pytest.raises(AttributeError, match="'sweep_mis' is not a metric of 01_graph_metrics"):
        view.sweep_mis
    with pytest.raises(KeyError):
        view.sweep_miss  # declared, but this file lacks it (older code): the page says so
    assert chapter.check_metrics({"labelling_counts": []})[:1] == ["missing field 'worked_example'"]
    assert "'labelling_counts' is a list, the schema says <class 'dict'>" in chapter.check_metrics({"labelling_counts": []})
    assert "undeclared field 'extra'" in chapter.check_metrics({"extra": 1})


def _comparison(effect):
    from thesislib.stats import Comparison

    return Comparison(effect, effect - 1, effect + 1, 5, 10, "inconclusive", "t", 0.95)


def test_mark_primary_tags_the_stored_comparison_a_claim_reads_and_only_it():
    from types import SimpleNamespace

    from thesislib.claims import Claim
    from thesislib.results import jsonable, mark_primary
    from thesislib.stats import Comparison

    read = lambda m: Comparison.from_dict(m["comparisons"]["b"])
    derived = lambda m: _comparison(m["comparisons"]["a"]["effect"] * 3)
    claim = lambda key, notebook, primary: Claim(key=key, where="", statement="", thesis="", notebook=notebook,
                                                 primary=primary, smallest_effect=0.1, smallest_effect_reason="r")
    claims = [claim("reads", "nb", read), claim("derives", "nb", derived), claim("other_file", "nb-vmrd", read),
              claim("missing", "nb", lambda m: read(m["absent"]))]
    chapter = SimpleNamespace(claims=claims, view=lambda m: m)
    stored = jsonable({"comparisons": {"a": _comparison(1.0).as_dict(), "b": _comparison(2.0).as_dict()}})
    marked = mark_primary(stored, chapter, "nb")
    assert marked == [("reads", ("comparisons", "b")), ("derives", ("primary", "derives"))]
    assert stored["comparisons"]["b"]["primary"] is True and stored["comparisons"]["b"]["claim"] == "reads"
    assert "primary" not in stored["comparisons"]["a"]  # an effect of 1 is not the claim's 2, nor the derived 3 × 1
    assert stored["primary"]["derives"]["effect"] == 3.0 and stored["primary"]["derives"]["primary"] is True
    assert Comparison.from_dict(stored["comparisons"]["b"]) == _comparison(2.0)  # still reads back as it was


@pytest.mark.after_notebooks
def test_every_comparative_claim_marks_one_primary_comparison_in_its_file(smoke_results):
    def tagged(value, key):
        if isinstance(value, dict):
            return int(value.get("claim") == key and value.get("primary") is True) + \
                sum(tagged(v, key) for v in value.values())
        return sum(tagged(v, key) for v in value) if isinstance(value, list) else 0

    for claim in all_claims():
        if claim.primary is not None and claim.notebook in smoke_results:
            assert tagged(smoke_results[claim.notebook]["metrics"], claim.key) == 1, claim.key


def test_mark_primary_tells_equal_comparisons_apart_by_what_the_claim_reads():
    from types import SimpleNamespace

    from thesislib.claims import Claim
    from thesislib.results import jsonable, mark_primary
    from thesislib.stats import Comparison

    reader = lambda key: (lambda m: Comparison.from_dict(m["comparisons"][key]))
    claims = [Claim(key=key, where="", statement="", thesis="", notebook="nb", primary=reader(key),
                    smallest_effect=0.1, smallest_effect_reason="r") for key in ("x", "y")]
    stored = jsonable({"comparisons": {k: _comparison(0.0).as_dict() for k in ("w", "x", "y")}})  # all three equal
    assert mark_primary(stored, SimpleNamespace(claims=claims, view=lambda m: m), "nb") == \
        [("x", ("comparisons", "x")), ("y", ("comparisons", "y"))]
    assert [stored["comparisons"][k].get("claim") for k in "wxy"] == [None, "x", "y"]
