"""What notebook 06 reports (``thesislib.traffic.distance.report``), on hand-made per-frame errors."""

import numpy as np
import pytest

from thesislib.stats import family_confidence
from thesislib.traffic.distance import report


def _errors(gain: float, runs: int = 3, frames: int = 20, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    control = 1.0 + rng.normal(0, 0.05, (runs, 1)) + rng.normal(0, 0.1, (runs, frames))
    return {"pixels": control - gain, "control": control, "no_pixel": control + 0.1}


def test_each_claims_primary_is_at_95_and_the_thesis_effect_judges_only_its_own_contrast():
    c = report.arm_comparisons(_errors(0.3), np.ones(20), 3, {"smallest_effect": 0.05, "thesis_effect": 0.2})
    assert list(c) == list(report.ARM_PAIRS)
    assert c["pixels_vs_no_pixel"].confidence == c["pixels_vs_control"].confidence == 0.95  # two claims' primaries
    assert c["control_vs_no_pixel"].confidence == pytest.approx(family_confidence(1))
    # Δ (the thesis's no-pixel mean minus its D_d mean) only on D_d against D_d^no-pixel, its own contrast
    assert c["pixels_vs_no_pixel"].thesis_effect == 0.2
    assert c["pixels_vs_control"].thesis_effect is None and c["control_vs_no_pixel"].thesis_effect is None
    assert all(v.smallest_effect == 0.05 for v in c.values())
    assert c["pixels_vs_control"].effect == pytest.approx(0.3) and c["control_vs_no_pixel"].effect == pytest.approx(0.1)


def test_the_noise_sweep_is_compared_over_the_levels_and_at_each_one():
    per_frame = lambda gain: np.stack([_errors(gain, seed=k)["pixels"] for k in range(3)], axis=1)  # (runs, levels, frames)
    sweeps = {"pixels": {"per_frame": per_frame(0.3), "frame_pairs": np.ones(20)},
              "control": {"per_frame": per_frame(0.0)}}
    over, by_level = report.noise_comparisons(sweeps, [0.0, 0.2, 0.4], 3, {"smallest_effect": 0.05})
    assert over.effect == pytest.approx(0.3) and over.confidence == 0.95
    assert list(by_level) == ["0.00", "0.20", "0.40"]
    assert all(c.confidence == pytest.approx(family_confidence(3)) for c in by_level.values())


def test_the_old_module_name_is_a_deprecated_alias_of_the_report():
    import importlib
    import sys

    sys.modules.pop("thesislib.traffic.distance_report", None)  # imported afresh, so that it warns
    with pytest.warns(DeprecationWarning, match="thesislib.traffic.distance.report"):
        alias = importlib.import_module("thesislib.traffic.distance_report")
    newer = {"format_runs"}  # added after the alias was deprecated: only under the new name
    public = [name for name in vars(report) if not name.startswith("_") and callable(getattr(report, name))
              and getattr(getattr(report, name), "__module__", None) == report.__name__ and name not in newer]
    assert public and all(getattr(alias, name) is getattr(report, name) for name in public)
    assert alias.ARM_PAIRS is report.ARM_PAIRS and alias.PRIMARY == report.PRIMARY


def test_each_run_is_formatted_with_three_decimals_and_an_undefined_one_as_a_dash():
    assert report.format_runs([0.41234, 1.5]) == "0.412, 1.500"
    assert report.format_runs([None, 2.0]) == "—, 2.000" and report.format_runs([]) == ""
