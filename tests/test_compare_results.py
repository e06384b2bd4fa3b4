"""tools/compare_results.py: the leaves of two results files, timings left out."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

import compare_results  # noqa: E402


def test_equal_numbers_pass_and_a_changed_one_is_named(tmp_path):
    metrics = {"f1": {"bin": [0.25, 0.5]}, "seconds": {"train": 3.0}, "verdict": "agrees"}
    for name, m in (("a", metrics), ("b", {**metrics, "seconds": {"train": 9.0}}),
                    ("c", {**metrics, "f1": {"bin": [0.25, 0.5 + 1e-6]}})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "01_graph_metrics.json").write_text(json.dumps({"metrics": m}))
    assert compare_results.differences(metrics, {**metrics, "seconds": {"train": 9.0}}) == (3, [])
    assert compare_results.main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0  # a timing is not a number of the run
    assert compare_results.differences(metrics, {**metrics, "f1": {"bin": [0.25, 0.5 + 1e-6]}})[1] == ["/f1/bin[1]"]
    assert compare_results.main([str(tmp_path / "a"), str(tmp_path / "c")]) == 1
    assert compare_results.differences({"x": 1.0}, {"x": 1.0 + 1e-12}) == (1, [])  # round-off is equal
    assert compare_results.differences({"x": 1}, {}) == (1, ["/x"])  # a missing leaf differs
