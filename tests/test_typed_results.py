"""The typed views of results files (``thesislib.typed_results``): what they refuse, and that a claim
reading a comparison through them still marks that stored comparison alone."""

from dataclasses import dataclass
from types import SimpleNamespace

import pytest

from thesislib.claims import Claim
from thesislib.profiles import Field, MetricsView
from thesislib.typed_results import Record, StoredComparisons, comparisons, field, mapping, number, numbers
from thesislib.results import jsonable, mark_primary
from thesislib.stats import Comparison


@dataclass(frozen=True)
class _Arm(Record):
    name: str
    f1: list = field(numbers)
    best: float | None = field(number)


def test_a_record_refuses_a_missing_or_an_unknown_key_and_names_them():
    arm = _Arm.from_dict({"name": "gn", "f1": [0.5, 0.25], "best": None})
    assert arm.f1 == [0.5, 0.25] and arm.best is None and arm.as_dict() == {"name": "gn", "f1": [0.5, 0.25],
                                                                             "best": None}
    with pytest.raises(KeyError, match=r"_Arm: missing \['f1', 'best'\]; unknown \['f1_runs'\]"):
        _Arm.from_dict({"name": "gn", "f1_runs": [0.5]})
    with pytest.raises(TypeError, match="expected a list of numbers"):
        _Arm.from_dict({"name": "gn", "f1": 0.5, "best": 1})
    with pytest.raises(TypeError, match="expected a number"):
        numbers([0.5, "0.5"])
    assert mapping(_Arm.from_dict)({"bin": {"name": "b", "f1": [], "best": 2}})["bin"].best == 2.0


def _comparison(effect: float) -> dict:
    return jsonable(Comparison(effect, effect - 1, effect + 1, 5, 10, "inconclusive", "jackknife", 0.95).as_dict())


def test_stored_comparisons_read_back_as_comparisons_at_any_depth_and_partial_ones_fail():
    view = comparisons({"a": _comparison(1.0), "by_level": {"0.2": _comparison(2.0)}, "epochs": 3,
                        "b": {**_comparison(3.0), "question": "which is better?"}})
    assert isinstance(view["a"], Comparison) and view["a"].effect == 1.0
    assert view["by_level"]["0.2"].effect == 2.0 and view["epochs"] == 3
    assert view.extra("b", "question") == "which is better?" and view.extra("a", "question", "a") == "a"
    assert isinstance(view["by_level"], StoredComparisons) and dict(view["by_level"].items())["0.2"].effect == 2.0
    older = {k: v for k, v in _comparison(1.0).items() if k not in ("smallest_effect", "dof", "run_variance")}
    assert comparisons({"old": older})["old"].smallest_effect is None  # a file from before δ was recorded
    partial = {k: v for k, v in _comparison(1.0).items() if k != "items"}
    with pytest.raises(KeyError, match=r"comparison 'x'/'y' lacks \['items'\]"):
        comparisons({"x": {"y": partial}})


def test_a_claim_reading_through_the_view_marks_the_one_comparison_it_reads():
    # two equal comparisons: the trace, not the values, tells which one the claim reads
    stored = {"comparisons": {"bin": {"first": _comparison(1.0), "second": _comparison(1.0)}}}
    chapter = SimpleNamespace(notebook="nb", metrics={"comparisons": Field(dict, "", parse=comparisons)})
    chapter.view = lambda m: MetricsView(chapter, m)
    chapter.claims = [Claim(key="reads", where="", statement="", thesis="", notebook="nb",
                            primary=lambda m: m.comparisons["bin"]["second"], smallest_effect=0.1,
                            smallest_effect_reason="r")]
    assert mark_primary(stored, chapter, "nb") == [("reads", ("comparisons", "bin", "second"))]
    assert stored["comparisons"]["bin"]["second"]["primary"] is True
    assert "primary" not in stored["comparisons"]["bin"]["first"]
