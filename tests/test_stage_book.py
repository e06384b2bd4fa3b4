"""A book renders the executed copies of the notebooks: the staged sources link the repository's
pages, configuration and the executed tree, and nothing is copied or rewritten."""

import importlib.util
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("stage", ROOT / "tools" / "stage_book.py")
stage = importlib.util.module_from_spec(spec)
spec.loader.exec_module(stage)


def test_staging_links_the_pages_the_configuration_and_the_executed_copies(tmp_path):
    executed = tmp_path / "executed"
    shutil.copytree(ROOT / "notebooks", executed)
    staging = stage.stage(executed, tmp_path / "src")
    assert (staging / "notebooks").resolve() == executed.resolve()
    for name in stage.LINKED:
        assert (staging / name).is_symlink() and (staging / name).resolve() == (ROOT / name).resolve()
    assert "_config.yml" in stage.LINKED  # the configuration itself, never an edited copy
    stage.stage(executed, staging)  # staging again replaces the folder


def test_the_configuration_never_executes_a_notebook():
    import yaml

    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert config["execute"]["execute_notebooks"] == "off"


def test_staging_refuses_a_folder_without_every_executed_notebook(tmp_path):
    executed = tmp_path / "executed"
    executed.mkdir()
    shutil.copy(ROOT / "notebooks" / "01_graph_metrics.ipynb", executed)
    with pytest.raises(SystemExit, match="lacks executed copies of 02_bin_scenes.ipynb"):
        stage.stage(executed, tmp_path / "src")
