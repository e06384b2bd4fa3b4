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


@pytest.mark.parametrize("notebook", ["05_spherical_disks", "06_vehicle_distances", "07_spherical_distances",
                                      "08_close_calls"])
def test_the_plan_lists_every_full_job_of_a_notebook(notebook, capsys):
    full = chapter(notebook).defaults("full")
    expected = {"05": lambda: 2 * full["runs"] * (len(full["channels"].split(",")) + 2),  # every c, two extra settings
                "06": lambda: full["runs_no_pixel"] + 2 * full["extra_runs"] + 2 * full["runs_pixels"],
                "07": lambda: 4 * full["runs"],  # four arms
                "08": lambda: full["runs"]}[notebook[:2]]()
    planned = _tool().plan(notebook)
    shown = capsys.readouterr().out
    assert planned["jobs"] == expected and planned["todo"] <= expected
    assert shown.count("  to run") + shown.count("  done") == expected


def test_the_plan_refuses_a_notebook_without_jobs():
    with pytest.raises(SystemExit, match="NB must be one of"):
        _tool().plan("04_projection_invariance")
