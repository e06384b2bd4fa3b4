"""tools/primaries.py: one line per primary comparison of a build, on hand-made rows (the columns
are thesislib.stats's own functions, a revised claim is marked, a row without a comparison is left
out, a bad profile is refused)."""

import importlib.util
from pathlib import Path

import pytest

from thesislib import claims, results
from thesislib.stats import Comparison, power_at_delta, runs_to_decide

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("primaries", ROOT / "tools" / "primaries.py")
primaries = importlib.util.module_from_spec(spec)
spec.loader.exec_module(primaries)


def test_one_line_per_primary_with_its_power_and_runs_to_decide(monkeypatch):
    decided = Comparison(0.05, 0.02, 0.08, 5, 40, "agrees", "jackknife", 0.95, 0.03, None, 4.0,
                         run_variance=0.0001, item_variance=0.0001, interaction_variance=0.00005)
    open_ = Comparison(0.01, -0.10, 0.12, 3, 40, "inconclusive", "jackknife", 0.95, 0.05, None, 2.0,
                       run_variance=0.0001, item_variance=0.0036, interaction_variance=0.0)
    rows = [{"key": "gn_beats_baseline", "notebook": "03_relationship_models", "primary": decided, "primary_full": None,
             "unit": "F1", "post_hoc": None},
            {"key": "learned_predictor", "notebook": "08_close_calls", "primary": open_, "primary_full": decided,
             "unit": "", "post_hoc": "abc1234"},
            {"key": "descriptive", "notebook": "02_bin_scenes", "primary": None, "primary_full": None, "unit": ""}]
    monkeypatch.setattr(claims, "comparison_rows", lambda current, full: rows)
    monkeypatch.setattr(results, "build_results", lambda root, profile: (Path(root) / profile, {}))
    monkeypatch.setattr(results, "load_results", lambda root, profile: {})
    table = primaries.lines("book", ROOT)
    assert len(table) == 2 + 3  # header, rule, three readings (the descriptive row has none)
    first = table[2].split(" | ")
    assert first[0] == "| gn_beats_baseline" and first[2] == "book" and first[3] == "+0.050 [+0.020, +0.080] F1"
    assert first[6] == "agrees" and first[7] == f"{power_at_delta(decided):.2f}"
    revised = [line for line in table if "learned_predictor" in line]
    assert len(revised) == 2 and all("post hoc, declared at abc1234" in line for line in revised)
    assert " | full (committed) | " in revised[1] and revised[0].endswith("| none: only more test items |")  # the items bind
    assert first[-1].strip(" |") == primaries._runs_to_decide(runs_to_decide(decided))


def test_a_bad_profile_is_refused():
    with pytest.raises(ValueError, match="profile must be one of smoke, book, full; got 'paper'"):
        primaries.lines("paper")
