"""Issue 45, seeds that misbehave: every paired comparison carries each seed's paired difference
(``Comparison.run_differences``) and its failed runs (``Comparison.failed_runs``, by the one rule of
``stats.failed_runs``), stores both in its dict, and reads files written before them."""

import json
from pathlib import Path

import numpy as np
import pytest

from thesislib.stats import (Comparison, compare, compare_f1, compare_successes, estimate, failed_runs,
                             per_run_differences)

ROOT = Path(__file__).resolve().parents[1]


def _arms(runs=6, items=12, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(0.1, 0.2, (runs, items)), rng.normal(0.0, 0.2, (runs, items))


def test_every_paired_comparison_carries_each_seeds_difference():
    a, b = _arms()
    c = compare(a, b)
    assert len(c.run_differences) == 6 and np.mean(c.run_differences) == pytest.approx(c.effect)
    np.testing.assert_allclose(c.run_differences, per_run_differences(a, b))
    np.testing.assert_allclose(compare(a, b, lower_is_better=True).run_differences,
                               per_run_differences(a, b, lower_is_better=True))
    w = np.arange(1, 13, dtype=float)
    np.testing.assert_allclose(compare(a, b, weights=w).run_differences, per_run_differences(a, b, weights=w))
    np.testing.assert_allclose(compare(a, b, method="bootstrap", n_boot=200).run_differences, c.run_differences)
    rng = np.random.default_rng(1)
    ca, cb = rng.integers(0, 6, (4, 10, 3)), rng.integers(0, 6, (4, 10, 3))
    f = compare_f1(ca, cb)
    np.testing.assert_allclose(f.run_differences, per_run_differences(ca, cb, score="f1"))
    assert np.mean(f.run_differences) == pytest.approx(f.effect)
    va, vb = rng.integers(0, 6, (4, 10, 2, 3)), rng.integers(0, 6, (4, 10, 2, 3))  # variants: their mean F1
    np.testing.assert_allclose(compare_f1(va, vb).run_differences, per_run_differences(va, vb, score="f1"))
    sa, sb = rng.integers(0, 2, (3, 30)), rng.integers(0, 2, (3, 30))
    s = compare_successes(sa, sb)
    np.testing.assert_allclose(s.run_differences, sa.mean(1) - sb.mean(1))
    one = compare_successes(sa[:1], sb[:1], single_run="judged")  # one run: its one difference
    assert one.run_differences == pytest.approx((sa[0].mean() - sb[0].mean(),))
    assert compare(a[:1], b[:1]).run_differences == pytest.approx((a[0].mean() - b[0].mean(),))
    # unpaired runs have no per-seed difference
    assert compare(a, b[:4], paired=False).run_differences is None
    # estimate with run_mean records each run's value, for a comparison built from it
    e = estimate(lambda r, i: (a - b)[np.ix_(r, i)].mean(), 6, 12, run_mean=True)
    np.testing.assert_allclose(e.run_values, c.run_differences)
    assert estimate(lambda r, i: (a - b)[np.ix_(r, i)].mean(), 6, 12).run_values is None


def test_the_differences_and_failed_runs_are_stored_and_older_files_still_read():
    a, b = _arms()
    c = compare(a, b)
    stored = json.loads(json.dumps(c.as_dict()))
    assert stored["run_differences"] == pytest.approx(list(c.run_differences)) and stored["failed_runs"] == []
    assert Comparison.from_dict(stored) == c and hash(c) == hash(Comparison.from_dict(stored))
    flagged = compare(a, b, validation=(a.mean(1), np.r_[np.nan, b.mean(1)[1:]]))
    back = Comparison.from_dict(json.loads(json.dumps(flagged.as_dict())))
    assert back == flagged and back.failed_runs == (("expected_worse", 0, "validation score is NaN"),)
    older = {k: v for k, v in stored.items() if k not in ("run_differences", "failed_runs")}
    old = Comparison.from_dict(older)
    assert old.run_differences is None and old.failed_runs is None and old.effect == c.effect
    # the committed full results files still pass their chapters' schemas, and their comparisons read back
    from thesislib.profiles import chapters
    from thesislib.typed_results import is_comparison

    def walk(node):
        if is_comparison(node):
            yield node
        elif isinstance(node, dict):
            for v in node.values():
                yield from walk(v)
    files = sorted((ROOT / "results" / "full").glob("*.json"))
    assert files
    for path in files:
        record = json.loads(path.read_text())
        assert chapters()[record["notebook"].split("-")[0]].check_metrics(record["metrics"]) == [], path.name
        for d in walk(record["metrics"]):
            assert Comparison.from_dict(d).run_differences == (None if d.get("run_differences") is None
                                                               else tuple(d["run_differences"]))


def test_a_failed_run_is_flagged_by_the_one_rule_and_kept():
    a, b = _arms()
    c = compare(a, b)
    assert c.failed_runs == ()
    validation = (a.mean(1), b.mean(1))
    trivial = float(np.sort(b.mean(1))[1]) + 1e-9  # two runs of the second arm below it
    flagged = compare(a, b, validation=validation, trivial=trivial)
    expected = failed_runs(validation[1], trivial)
    assert len(expected) == 2
    assert [(arm, run) for arm, run, _ in flagged.failed_runs] == [("expected_worse", r) for r in expected]
    assert all(why == f"validation {expected[r]}" for _, r, why in flagged.failed_runs)
    # kept: the same comparison, flagged
    assert (flagged.effect, flagged.low, flagged.high, flagged.n) == (c.effect, c.low, c.high, c.n)
    # 0/1 outcomes and F1 take the same hook
    rng = np.random.default_rng(2)
    s = compare_successes(rng.integers(0, 2, (3, 20)), rng.integers(0, 2, (3, 20)),
                          validation=([0.9, 0.2, 0.8], [0.7, 0.6, 0.5]), trivial=0.3)
    assert s.failed_runs == (("expected_better", 1, "validation score 0.2 is worse than the trivial predictor's 0.3"),)
    counts = rng.integers(0, 5, (3, 8, 3))
    assert compare_f1(counts, counts[::-1], validation=([0.5, np.inf, 0.4], [0.5, 0.5, 0.5])).failed_runs == (
        ("expected_better", 1, "validation score is infinite"),)
    # the trivial floor is of validation scores; a compared score that is not finite is refused, naming its run
    with pytest.raises(ValueError, match="validation"):
        compare(a, b, trivial=0.0)
    with pytest.raises(ValueError, match="one row per run"):
        compare(a, b, validation=(a.mean(1), b.mean(1)[:3]))
    with pytest.raises(ValueError, match=r"NaN or an infinite value in run 1: a failed run"):
        compare(np.array([0.1, np.nan, 0.2]), np.zeros(3))
