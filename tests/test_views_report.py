"""Notebook 07's gate (thesislib.traffic.views.report): a view's generalisation gap is tested only where
the view beats the rays-only control on seen poses, and a gated comparison keeps its interval."""

import numpy as np
import pytest

from thesislib.claims import Declaration
from thesislib.stats import Comparison
from thesislib.traffic.views import report
from thesislib.traffic.views.report import PRIMARY, TEST_SETS, gap_arms, gates, view_comparisons

RUNS, FRAMES = 5, 40


def _scored(errors: dict, seed: int = 0) -> dict:
    """``errors[(arm, poses)]``: the mean error on every test set, with a little per-frame noise
    (the same noise for every arm, so the pairs are tight)."""
    rng = np.random.default_rng(seed)
    noise = rng.normal(0, 0.05, (RUNS, FRAMES))
    return {(arm, poses, k): {"per_frame": {t: mean + noise[k] + 0.01 * rng.normal(size=FRAMES) for t in TEST_SETS}}
            for (arm, poses), mean in errors.items() for k in range(RUNS)}


WEIGHTS = {t: np.ones(FRAMES) for t in TEST_SETS}
EFFECTS = {"smallest_effect": 0.05, "thesis_effect": None}


def test_a_gap_is_tested_only_where_both_views_beat_rays_only_on_seen_poses():
    # the spherical view loses less than planar, but neither beats rays only: nothing to lose
    errors = {("rays_only", "seen"): 1.0, ("planar", "seen"): 1.3, ("spherical", "seen"): 1.0,
              ("planar", "all"): 1.0, ("spherical", "all"): 1.0}
    out = view_comparisons(_scored(errors), WEIGHTS, EFFECTS)
    primary = out[PRIMARY]
    assert primary.effect == pytest.approx(0.3, abs=0.02) and primary.low > 0  # the interval would say agrees
    assert primary.verdict == "inconclusive" and "spherical and planar" in primary.gated
    assert primary.confidence == 0.95 and out["planar_vs_rays_only_seen"].confidence == 0.95  # the gates at 95 %
    assert gates(out) == {a: {"comparison": f"{a}_vs_rays_only_seen", "verdict": out[f"{a}_vs_rays_only_seen"].verdict,
                              "passed": False} for a in ("planar", "spherical")}
    # the claim reads it gated; the earlier declaration, made without a gate, reads the interval as it did
    assert primary.judged(0.05, None).verdict == "inconclusive"
    earlier = Declaration(measured="gap", comparator="planar", revised_in="abc1234", reason="r", smallest_effect=0.05,
                          smallest_effect_reason="r")
    assert earlier.judge(primary).verdict == "agrees" and earlier.judge(primary).gated is None


def test_views_that_beat_rays_only_have_their_gap_tested():
    errors = {("rays_only", "seen"): 1.5, ("planar", "seen"): 1.3, ("spherical", "seen"): 1.0,
              ("planar", "all"): 1.0, ("spherical", "all"): 1.0}
    out = view_comparisons(_scored(errors), WEIGHTS, EFFECTS)
    assert all(g["passed"] for g in gates(out).values())
    assert out[PRIMARY].gated is None and out[PRIMARY].verdict == "agrees"
    assert {f"gap_spherical_vs_planar_{t}" for t in TEST_SETS[1:]} <= set(out)  # steeper and taller too


def test_one_failing_view_gates_the_gap_and_names_it():
    errors = {("rays_only", "seen"): 1.2, ("planar", "seen"): 1.0, ("spherical", "seen"): 1.2,
              ("planar", "all"): 0.9, ("spherical", "all"): 1.0}
    out = view_comparisons(_scored(errors), WEIGHTS, EFFECTS)
    assert out[PRIMARY].gated == "the gate: spherical not shown to beat rays only on seen poses"
    assert [a for a, g in gates(out).items() if g["passed"]] == ["planar"]


def test_a_gated_comparison_round_trips_and_a_passed_gate_changes_nothing():
    c = Comparison(0.1, 0.02, 0.2, 5, 40, "agrees", "jackknife", 0.95, 0.05)
    assert c.gate(True, "why") is c
    gated = c.gate(False, "why")
    assert gated.verdict == "inconclusive" and Comparison.from_dict(gated.as_dict()) == gated
    assert "not tested: why" in str(gated)
    assert Comparison.from_dict({k: v for k, v in c.as_dict().items() if k != "gated"}).gated is None  # older files


def test_gap_arms_reads_a_gaps_name():
    assert gap_arms("gap_spherical_vs_planar_extrapolated") == ("spherical", "planar")
    assert gap_arms("gap_whole_frame_vs_whole_frame_planar_steeper") == ("whole_frame", "whole_frame_planar")
    assert gap_arms("spherical_vs_rays_only_seen") == ()
    assert report.gate_name("planar") == "planar_vs_rays_only_seen"


def test_the_rays_only_arms_own_gap_needs_only_planars_gate():
    errors = {("rays_only", "seen"): 1.5, ("planar", "seen"): 1.0, ("spherical", "seen"): 1.0,
              ("rays_only", "all"): 1.5, ("planar", "all"): 0.9, ("spherical", "all"): 1.0}
    out = view_comparisons(_scored(errors), WEIGHTS, EFFECTS)
    assert "rays_only_vs_rays_only_seen" not in out and set(gates(out)) == {"planar", "spherical"}
    assert out["gap_rays_only_vs_planar_extrapolated"].gated is None
    assert not any(name.endswith(("_steeper", "_taller")) for name in out if not name.startswith("gap_"))
