"""A book renders the executed copies of the notebooks: the staged sources link the repository's
pages, configuration and the executed tree, nothing is copied or rewritten, and a tree with a copy
that is missing or not current is refused."""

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
    shutil.copytree(ROOT / "notebooks", executed / "notebooks")
    staging = stage.stage("book", executed, tmp_path / "src", check=False)
    assert (staging / "notebooks").resolve() == (executed / "notebooks").resolve()
    for name in stage.LINKED:
        assert (staging / name).is_symlink() and (staging / name).resolve() == (ROOT / name).resolve()
    assert not [p for p in staging.iterdir() if not p.is_symlink()]  # links only: nothing copied or edited
    stage.stage("book", executed, staging, check=False)  # staging again replaces the folder


def test_the_configuration_never_executes_a_notebook():
    import yaml

    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert config["execute"]["execute_notebooks"] == "off"


def test_staging_refuses_a_tree_with_a_missing_or_stale_copy(tmp_path):
    executed = tmp_path / "executed"
    (executed / "notebooks").mkdir(parents=True)
    shutil.copy(ROOT / "notebooks" / "01_graph_metrics.ipynb", executed / "notebooks")  # bare: never executed here
    with pytest.raises(SystemExit, match=r"01_graph_metrics \(made under another.*02_bin_scenes \(no executed copy\)"):
        stage.stage("book", executed, tmp_path / "src")
    assert not (tmp_path / "src").exists()
    with pytest.raises(SystemExit, match="profile must be one of smoke, book, full; got 'paper'"):
        stage.stage("paper", executed, tmp_path / "src")
