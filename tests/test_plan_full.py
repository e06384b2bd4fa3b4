"""tools/plan_full.py: the full profile's jobs, built by the functions the notebooks call."""

import importlib.util
from pathlib import Path

import pytest

from thesislib.profiles import chapter

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("plan_full", ROOT / "tools" / "plan_full.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _jobs_07(full):
    """Notebook 07 at full: the pilot (every arm, rate and pilot seed), then each arm's seen runs and,
    for the reference arms, as many all-poses runs."""
    seen = {"rays_only": full["runs"], "planar": full["runs"], "spherical": full["runs"],
            "normalised": full["secondary_runs"], "planar_pixel_coords": full["secondary_runs"]}
    seen |= {a: full["whole_frame_runs"] for a in ("whole_frame", "whole_frame_planar") if full["whole_frame_runs"]}
    pilot = len(seen) * len(full["lr_grid"].split(",")) * full["pilot_seeds"]
    return pilot + sum(seen.values()) + sum(seen.get(a, 0) for a in full["reference_arms"].split(","))


@pytest.mark.parametrize("notebook", ["03_relationship_models", "05_spherical_disks", "06_vehicle_distances",
                                      "07_spherical_distances", "08_close_calls", "09_picking_order"])
def test_the_plan_lists_every_full_job_of_a_notebook(notebook, capsys):
    full = chapter(notebook).defaults("full")
    n03 = chapter("03_relationship_models").defaults("full")
    ablation = 9 * n03["ablation_runs"] - n03["runs"] * (n03["ablation_iterations"] == n03["iterations"])
    # two detectors, the fold detectors, both models' runs on ground truth and on detections, the GN's mix runs
    trained = full["detector_folds"] + 2 * (full["detection_runs"] + full["mix_runs"] + full["baseline_detection_runs"]) if notebook[:2] == "03" else 0
    expected = {"03": lambda: 2 + 4 * full["runs"] + ablation + 4 * full["rgbd_runs"] + trained,
                "05": lambda: 2 * full["runs"] * (len(full["channels"].split(",")) + 2),  # every c, two extra settings
                "06": lambda: full["runs_no_pixel"] + 2 * full["extra_runs"] + 2 * full["runs_pixels"],
                "07": lambda: _jobs_07(full),
                "08": lambda: full["runs"],
                "09": lambda: (1 + 4 * full["model_runs"] + 2 * -(-full["n_scenes"] // 6)  # episodes, and calibration
                               + 2 * -(-full["calibration_scenes"] // 6))}[notebook[:2]]()
    planned = _tool().plan(notebook)
    shown = capsys.readouterr().out
    assert planned["jobs"] == expected and planned["todo"] <= expected
    assert shown.count("  to run") + shown.count("  done") == expected


def test_the_plan_refuses_a_notebook_without_jobs():
    with pytest.raises(SystemExit, match="NB must be one of"):
        _tool().plan("04_projection_invariance")
