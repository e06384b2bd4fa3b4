"""The data caches are keyed on the code their generators import, read from the imports themselves."""

import shutil
from pathlib import Path

import pytest

from thesislib.codehash import source_digest, source_files

ROOT = Path(__file__).resolve().parents[1]
BIN, TRAFFIC = "thesislib.binpicking.sim.dataset", "thesislib.traffic.sim.frames"


@pytest.fixture()
def tree(tmp_path):
    shutil.copytree(ROOT / "thesislib", tmp_path / "thesislib", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def test_the_generators_sources_follow_their_imports():
    names = lambda module: {p.relative_to(ROOT).as_posix() for p in source_files(module, ROOT)}
    traffic, bins = names(TRAFFIC), names(BIN)
    assert {"thesislib/camera.py", "thesislib/traffic/sim/scene.py", "thesislib/traffic/sim/boxes.py"} <= traffic
    assert {"thesislib/binpicking/sim/scenes.py", "thesislib/binpicking/sim/objects.py",
            "thesislib/graphs/__init__.py"} <= bins
    assert not any(p.startswith("thesislib/spherical/") for p in traffic | bins)
    assert not any(p.startswith("thesislib/traffic/distance/") for p in traffic)  # the models do not make the frames
    # nor do the pairs' reader and notebook 07's pose sets (which key only the frames of moving cameras)
    assert not {"thesislib/traffic/dataset.py", "thesislib/traffic/sim/poses.py"} & traffic
    assert "thesislib/profiles.py" not in bins  # imported only inside a function of the results writer


def test_infrastructure_edits_keep_the_data_keys(tree):
    before = {m: source_digest(m, tree) for m in (BIN, TRAFFIC)}
    for name in ("results.py", "shards.py", "__init__.py"):
        with open(tree / "thesislib" / name, "a") as f:
            f.write("\n# a provenance field\n")
    assert {m: source_digest(m, tree) for m in (BIN, TRAFFIC)} == before


def test_touching_the_camera_changes_the_traffic_key_and_not_the_bins(tree):
    before = {m: source_digest(m, tree) for m in (BIN, TRAFFIC)}
    with open(tree / "thesislib" / "camera.py", "a") as f:
        f.write("\n# a change to the projection\n")
    assert source_digest(TRAFFIC, tree) != before[TRAFFIC] and source_digest(BIN, tree) == before[BIN]


def test_touching_the_spherical_layers_changes_neither(tree):
    before = {m: source_digest(m, tree) for m in (BIN, TRAFFIC)}
    assert (tree / "thesislib" / "spherical" / "layers.py").is_file()
    with open(tree / "thesislib" / "spherical" / "layers.py", "a") as f:
        f.write("\n# faster\n")
    assert {m: source_digest(m, tree) for m in (BIN, TRAFFIC)} == before
    with open(tree / "thesislib" / "binpicking" / "sim" / "objects.py", "a") as f:
        f.write("\n# another shape\n")
    assert source_digest(BIN, tree) != before[BIN] and source_digest(TRAFFIC, tree) == before[TRAFFIC]


def test_only_the_frames_of_moving_cameras_are_keyed_on_the_pose_sets(tmp_path, monkeypatch):
    """Notebook 06's frames (one fixed camera) do not follow notebook 07's pose module; 07's do."""
    from thesislib.traffic import intersection_camera
    from thesislib.traffic.sim import frames
    from thesislib.traffic.sim.poses import PoseRanges

    asked, real = [], frames.source_digest
    monkeypatch.setattr(frames, "source_digest", lambda module, *a, **k: asked.append(module) or real(module, *a, **k))
    fixed = frames.dataset_folder(tmp_path, 0, intersection_camera(), 30.0)
    assert asked == [TRAFFIC]
    moving = frames.dataset_folder(tmp_path, 0, intersection_camera(), 30.0, poses=(PoseRanges(), "seen"))
    assert asked[1:] == [TRAFFIC, "thesislib.traffic.sim.poses"] and moving != fixed


def test_unknown_modules_are_refused():
    with pytest.raises(ValueError, match="module must be a thesislib module"):
        source_files("thesislib.nothing_here", ROOT)


def test_a_notebooks_sources_are_what_its_cells_import():
    from thesislib.codehash import notebook_sources

    names = lambda nb: {p.relative_to(ROOT).as_posix() for p in notebook_sources(ROOT / "notebooks" / f"{nb}.ipynb", ROOT)}
    graphs, spherical = names("01_graph_metrics"), names("05_spherical_disks")
    assert "thesislib/graphs/metrics.py" in graphs and not any(p.startswith("thesislib/spherical/") for p in graphs)
    assert {"thesislib/spherical/rpn.py", "thesislib/spherical/layers.py", "thesislib/stats.py"} <= spherical
