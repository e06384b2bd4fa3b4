"""The smoke book renders the notebooks nbmake executed: the staged sources link the repository's
pages and use the executed copies, with execution switched off."""

import importlib.util
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("stage", ROOT / "tools" / "stage_smoke_book.py")
stage = importlib.util.module_from_spec(spec)
spec.loader.exec_module(stage)


def test_staging_links_the_pages_and_switches_execution_off(tmp_path):
    executed = tmp_path / "executed"
    shutil.copytree(ROOT / "notebooks", executed)
    staging = stage.stage(executed, tmp_path / "src")
    assert (staging / "notebooks").resolve() == executed.resolve()
    for name in stage.LINKED:
        assert (staging / name).resolve() == (ROOT / name).resolve()
    config = (staging / "_config.yml").read_text()
    assert 'execute_notebooks: "off"' in config and "execute_notebooks: cache" not in config
    assert config.replace('"off"', "cache") == (ROOT / "_config.yml").read_text()
    stage.stage(executed, staging)  # staging again replaces the folder


def test_staging_refuses_a_folder_without_every_executed_notebook(tmp_path):
    executed = tmp_path / "executed"
    executed.mkdir()
    shutil.copy(ROOT / "notebooks" / "01_graph_metrics.ipynb", executed)
    with pytest.raises(SystemExit, match="lacks executed copies of 02_bin_scenes.ipynb"):
        stage.stage(executed, tmp_path / "src")
