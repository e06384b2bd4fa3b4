"""The shared frame: profiles and validation, seeding, results files."""

import json
import os

import numpy as np
import pytest

from thesislib import __version__
from thesislib.profiles import PROFILES, SEED_BLOCKS, Param, chapters, resolve, resolve_notebook
from thesislib.reproducibility import choose_device, seed_everything
from thesislib.results import ISA_LIMITS, Run, atomic_write_text, jsonable, load_results, repo_root


def test_version_is_exposed():
    from importlib.metadata import version

    assert version("thesislib") == __version__


@pytest.mark.parametrize("notebook", sorted(chapters()))
@pytest.mark.parametrize("profile", PROFILES)
def test_every_profile_resolves_to_its_values(notebook, profile):
    params = resolve_notebook(notebook, profile)
    assert params["profile"] == profile and params["seed"] == SEED_BLOCKS[profile]  # the profile's block
    chapter = chapters()[notebook]
    assert {k: params[k] for k in chapter.params} == chapter.defaults(profile)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(profile="huge"), "profile must be one of smoke, book, full"),
        (dict(device="tpu"), "device must be one of auto, cpu, cuda"),
        (dict(seed=-1), "seed must be a non-negative integer"),
        (dict(seed=1.5), "seed"),
        (dict(seed=2 ** 32), r"seed must be below 2\*\*32"),  # numpy's legacy np.random.seed takes no larger
        (dict(n_scenes=-3), "n_scenes must be"),
        (dict(n_scenes=0), "n_scenes must be"),
        (dict(n_scenes=True), "n_scenes must be a positive integer, got True"),
        (dict(n_scenes="ten"), "n_scenes must be a positive integer, got 'ten'"),
        (dict(max_rate=1.5), r"max_rate must be a number in \[0, 1\], got 1.5"),
        (dict(max_rate=float("nan")), r"max_rate must be a number in \[0, 1\], got nan"),
        (dict(n_sceens=3), "unknown parameter"),
        (dict(results_dir=""), "results_dir"),
    ],
)
def test_bad_parameters_name_the_parameter(kwargs, match):
    profile = kwargs.pop("profile", "smoke")
    with pytest.raises(ValueError, match=match):
        resolve_notebook("01_graph_metrics", profile, **kwargs)


def test_overrides_beat_profile_defaults():
    params = resolve_notebook("01_graph_metrics", "smoke", n_scenes=7, seed=3)
    assert params["n_scenes"] == 7 and params["seed"] == 3
    assert params["n_rates"] == chapters()["01_graph_metrics"].params["n_rates"].smoke


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n_val=11), r"n_val, n_test and detector_holdout must leave the detector at least 4 training scenes"),
        (dict(detector_holdout=9), r"detector_holdout must leave the detector at least 4"),
        (dict(fragment_pixels=-1), r"fragment_pixels must be an integer in \[0, 65536\]"),
        (dict(score_threshold=1.5), r"score_threshold must be None or a number in \[0, 1\]"),
        (dict(rgbd_runs=-1), r"rgbd_runs must be an integer in \[0, 50\]"),
        (dict(rgbd_runs=2), r"rgbd_runs must be at most runs"),
        (dict(families="bin, table"), "families must be distinct values of bin, table"),
        (dict(families="bin,bin"), "families must be distinct values"),
        (dict(families="table"), "ablation_family must be one of families"),
        (dict(checkpoints=7), "checkpoints must be at most iterations"),
        (dict(timing_objects="2,61"), r"timing_objects must be integers in \[2, 60\]"),
        (dict(timing_objects="two"), "timing_objects must be integers"),
        (dict(imbalance="balanced"), "imbalance must be one of ratio, sqrt, none"),
    ],
)
def test_relationship_notebook_checks_its_parameters_before_work(kwargs, match):
    with pytest.raises(ValueError, match=match):
        resolve_notebook("03_relationship_models", "smoke", **kwargs)
    assert resolve_notebook("03_relationship_models", "smoke", families="table", ablation_family="table")["families"] == "table"
    # the score threshold is chosen unless given
    assert resolve_notebook("03_relationship_models", "smoke")["score_threshold"] is None
    assert resolve_notebook("03_relationship_models", "smoke", score_threshold=0.3)["score_threshold"] == 0.3


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n_scenes=4), r"n_scenes must be at most notebook 03's n_test"),  # smoke: 3 test scenes per family
        (dict(n_scenes=0), r"n_scenes must be an integer in \[1, 999999\]"),
        (dict(model_runs=2), r"model_runs must be at most notebook 03's runs"),
        (dict(policies="oracle,greedy"), "policies must be distinct values of oracle, gn"),
        (dict(policies="oracle,oracle"), "policies must be distinct values"),
        (dict(settle_steps=-1), r"settle_steps must be an integer in \[0, 10000\]"),
        (dict(max_picks=1.5), "max_picks must be an integer"),
    ],
)
def test_picking_notebook_checks_its_parameters_before_work(kwargs, match):
    with pytest.raises(ValueError, match=match):
        resolve_notebook("09_picking_order", "smoke", **kwargs)
    assert resolve_notebook("09_picking_order", "smoke", policies="direct")["policies"] == "direct"


def test_unknown_notebook():
    with pytest.raises(ValueError, match="notebook must be one of"):
        resolve_notebook("99_nothing", "smoke")


def test_param_choices_bounds_and_kinds():
    param = Param(str, smoke="bin", book="bin", full="table", help="a family", choices=("bin", "table"))
    assert param.check("family", "bin") == "bin" and param.default("full") == "table"
    with pytest.raises(ValueError, match="family must be one of bin, table"):
        param.check("family", "shelf")
    with pytest.raises(ValueError, match=r"x must be an integer <= 3, got 5"):
        resolve("smoke", {"x": Param(int, smoke=5, book=1, full=1, help="a count", high=3)})
    assert resolve("book", {"x": Param(int, smoke=5, book=1, full=1, help="a count", high=3)})["x"] == 1
    with pytest.raises(TypeError, match="kind must be one of int, float, str"):
        Param(list, smoke=[], book=[], full=[], help="no lists")


def test_seeding_is_reproducible():
    import torch

    a = seed_everything(11)
    x = (a.random(3), np.random.random(3), torch.rand(3))
    b = seed_everything(11)
    y = (b.random(3), np.random.random(3), torch.rand(3))
    assert np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) and torch.equal(x[2], y[2])


def test_seeding_sets_torch_deterministic_without_importing_inductor():
    """The flags torch.use_deterministic_algorithms(True, warn_only=True) sets, in a fresh process,
    and not the import of torch._inductor.config that the public function makes."""
    import subprocess
    import sys

    code = ("import sys, torch; from thesislib.reproducibility import seed_everything; seed_everything(0); "
            "print(torch.are_deterministic_algorithms_enabled(), torch.is_deterministic_algorithms_warn_only_enabled(), "
            "'torch._inductor.config' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["True", "True", "False"]


def test_seeding_calls_the_public_function_where_inductor_is_loaded(monkeypatch):
    """There it costs nothing more, and torch.compile gets the flag too."""
    import sys
    import types

    import torch

    calls = []
    monkeypatch.setitem(sys.modules, "torch._inductor.config", sys.modules.get("torch._inductor.config")
                        or types.ModuleType("torch._inductor.config"))
    monkeypatch.setattr(torch, "use_deterministic_algorithms", lambda mode, warn_only: calls.append((mode, warn_only)))
    seed_everything(0)
    assert calls == [(True, True)]


def test_device_choice():
    import torch

    assert choose_device("cpu") == "cpu"
    assert choose_device("auto") == ("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(ValueError, match="device must be one of"):
        choose_device("gpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="no CUDA device"):
            choose_device("cuda")


def test_jsonable():
    assert jsonable({"a": np.float32(0.5), "b": np.arange(3), "c": (np.int64(2), float("nan")), 1: True}) == {
        "a": 0.5, "b": [0, 1, 2], "c": [2, None], "1": True}
    with pytest.raises(TypeError):
        jsonable({"x": object()})


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "deep" / "file.json"
    atomic_write_text(target, "one")
    atomic_write_text(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in target.parent.iterdir()] == ["file.json"]


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    target = tmp_path / "file.json"
    atomic_write_text(target, "old")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["file.json"]


def test_results_file_has_the_conventions_fields(tmp_path):
    params = resolve_notebook("01_graph_metrics", "smoke", results_dir=str(tmp_path))
    run = Run("01_graph_metrics", params)
    path = run.write({"f1": np.float64(0.25), "curve": np.array([1.0, 2.0])}, device="cpu")
    assert path == tmp_path / "smoke" / "01_graph_metrics.json"
    record = json.loads(path.read_text())
    assert record["notebook"] == "01_graph_metrics" and record["profile"] == "smoke"
    assert record["params"]["n_scenes"] == params["n_scenes"]
    assert record["metrics"] == {"f1": 0.25, "curve": [1.0, 2.0]}
    prov = record["provenance"]
    assert set(prov) >= {"git_rev", "git_dirty", "thesislib_version", "packages", "device", "cpu", "started", "elapsed_s"}
    assert prov["cpu"]["cores"] >= 1 and set(prov["cpu"]["limits"]) <= set(ISA_LIMITS)
    assert prov["thesislib_version"] == __version__ and prov["device"] == "cpu"
    assert "torch" in prov["packages"] and "numpy" in prov["packages"]
    assert load_results(tmp_path, "smoke")["01_graph_metrics"]["metrics"]["f1"] == 0.25
    assert load_results(tmp_path, "full") == {}


def test_relative_results_dir_is_taken_from_the_repository_root(monkeypatch, tmp_path):
    root = repo_root()
    assert (root / "_config.yml").is_file()
    monkeypatch.chdir(root / "notebooks")
    run = Run("x", {"results_dir": "results", "profile": "smoke"})
    assert run.path == root / "results" / "smoke" / "x.json"


def test_custom_runs_never_write_over_a_profile(tmp_path, monkeypatch):
    """A rerun with other parameters than its profile's (the README's `-p seed 3`) goes to
    results/custom/<hash>/; a full run goes to results/unpublished/ unless it is published."""
    monkeypatch.delenv("THESISLIB_PUBLISH", raising=False)
    base = dict(results_dir=str(tmp_path))
    plain = Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", **base))
    assert plain.path == tmp_path / "book" / "06_vehicle_distances.json" and plain.custom == {}
    workers = Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", workers=8, **base))
    assert workers.custom == {} and workers.path == plain.path  # how many processes simulate changes nothing
    seeded = Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", seed=3, **base))
    sized = Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", k_noise=0.1, **base))
    assert seeded.custom == {"seed": 3} and sized.custom == {"k_noise": 0.1}
    assert seeded.path.parent.parent.parent == tmp_path / "custom" and seeded.path.parent.name == "book"
    assert seeded.path != sized.path  # one folder per set of parameters
    again = Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", seed=3, device="cpu", **base))
    assert again.path == seeded.path  # where it runs does not make it another run
    assert json.loads(seeded.write({}, device="cpu").read_text())["custom"] == {"seed": 3}
    # the default value given explicitly is not custom
    assert Run("06_vehicle_distances", resolve_notebook("06_vehicle_distances", "book", k_noise=0.2, **base)).custom == {}
    full = resolve_notebook("01_graph_metrics", "full", **base)
    assert Run("01_graph_metrics", full).path == tmp_path / "unpublished" / "full" / "01_graph_metrics.json"
    # full's seed is its block, not 0: a full run given book's seed 0 is a custom run
    assert full["seed"] == SEED_BLOCKS["full"] != 0 and Run("01_graph_metrics", full).custom == {}
    at_zero = Run("01_graph_metrics", resolve_notebook("01_graph_metrics", "full", seed=0, **base))
    assert at_zero.custom == {"seed": 0} and at_zero.path.parent.parent.parent == tmp_path / "custom"
    monkeypatch.setenv("THESISLIB_PUBLISH", "1")
    published = Run("01_graph_metrics", full)
    published._start.update(git_dirty=False, git_rev="abc")  # as from a clean checkout
    assert published.path == tmp_path / "full" / "01_graph_metrics.json"
    # a run on other data sets its families itself: that is its variant, not a custom run
    params = resolve_notebook("03_relationship_models", "smoke", **base)
    params.update(families="vmrd", ablation_family="vmrd", data_source="vmrd")
    assert Run("03_relationship_models", params, variant="vmrd", implied=("families", "ablation_family")).custom == {}
    assert Run("03_relationship_models", params, variant="vmrd").custom == {"families": "vmrd", "ablation_family": "vmrd"}


def test_results_name_the_code_that_made_them(tmp_path):
    """Provenance hashes every thesislib module in use (infrastructure left out) as the run starts;
    a module edited since is named, and so is an edited notebook."""
    import thesislib.graphs.metrics  # noqa: F401  (in use, whatever else this test session imported)
    from thesislib.results import changed_code

    params = resolve_notebook("01_graph_metrics", "smoke", results_dir=str(tmp_path))
    record = json.loads(Run("01_graph_metrics", params).write({}, device="cpu").read_text())
    code = record["provenance"]["code"]
    assert {"thesislib/reproducibility.py", "thesislib/graphs/metrics.py"} <= set(code)
    assert "thesislib/results.py" not in code
    assert record["provenance"]["notebook_code"] and "changed_during_run" not in record["provenance"]
    assert changed_code(record) == []
    root = tmp_path / "repo"
    for path in [*code, "notebooks/01_graph_metrics.ipynb"]:
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_bytes((repo_root() / path).read_bytes())
    assert changed_code(record, root) == []
    first, second = sorted(code)[:2]
    (root / first).write_text("# edited\n")
    (root / second).unlink()
    assert changed_code(record, root) == sorted([first, second])
    nb = json.loads((root / "notebooks" / "01_graph_metrics.ipynb").read_text())
    code_cell = next(c for c in nb["cells"] if c["cell_type"] == "code" and "parameters" not in c["metadata"].get("tags", []))
    code_cell["source"] = "".join(code_cell["source"]) + "\nx = 1"
    (root / "notebooks" / "01_graph_metrics.ipynb").write_text(json.dumps(nb))
    assert "notebooks/01_graph_metrics.ipynb" in changed_code(record, root)
    assert changed_code({"provenance": {}}) is None and changed_code({"provenance": None}) is None


def test_records_without_hashes_ask_git_about_their_notebooks_modules():
    """The committed full files predate the hashes: git names what changed since their revision,
    among the modules the notebook imports (and the notebook itself)."""
    from thesislib.results import _git, changed_code

    head = _git("rev-parse", "HEAD")
    if head is None:
        pytest.skip("not a git checkout")
    assert changed_code({"notebook": "01_graph_metrics", "provenance": {"git_rev": head}}) is not None
    first = _git("rev-list", "--max-parents=0", "HEAD").splitlines()[0]
    if first == head:
        pytest.skip("a clone with one commit has no older revision to compare with")
    changed = changed_code({"notebook": "04_projection_invariance", "provenance": {"git_rev": first}})
    assert changed and all(p.startswith(("thesislib/", "notebooks/04")) for p in changed)
    assert not any(p.startswith(("thesislib/spherical/", "thesislib/binpicking/")) for p in changed)


def test_publishing_needs_a_clean_tree_and_unchanged_code(tmp_path, monkeypatch):
    from thesislib import results as results_module

    monkeypatch.setenv("THESISLIB_PUBLISH", "1")
    full = resolve_notebook("01_graph_metrics", "full", results_dir=str(tmp_path))
    run = Run("01_graph_metrics", full)
    run._start.update(git_dirty=False, git_rev="abc")
    assert run.path == tmp_path / "full" / "01_graph_metrics.json"
    run._start["git_dirty"] = True  # uncommitted changes when it started
    assert run.path.parent == tmp_path / "unpublished" / "full"
    run._start.update(git_dirty=False, git_rev="unknown")  # no commit to name
    assert run.path.parent == tmp_path / "unpublished" / "full"
    run._start["git_rev"] = "abc"
    monkeypatch.setattr(results_module, "code_hashes", lambda: {p: "edited" for p in run._start["code"]})
    assert run.path.parent == tmp_path / "unpublished" / "full"  # a module changed while it ran
    record = json.loads(run.write({}, device="cpu").read_text())
    assert record["provenance"]["changed_during_run"] == sorted(run._start["code"])
    assert record["provenance"]["code"] == run._start["code"]  # the hashes of what ran


def test_a_cpu_only_notebook_records_cpu_whatever_device_it_was_given(tmp_path):
    for notebook, expected in (("04_projection_invariance", "cpu"), ("05_spherical_disks", "cuda")):
        params = resolve_notebook(notebook, "smoke", results_dir=str(tmp_path))
        record = json.loads(Run(notebook, params).write({}, device="cuda").read_text())
        assert chapters()[notebook].cpu_only == (expected == "cpu") and record["provenance"]["device"] == expected


def _scope(notebook, **values):
    """A notebook's globals after its parameters cell (and papermill's injected values)."""
    import os
    from typing import Optional

    from thesislib.profiles import chapter

    ch = chapter(notebook)
    scope = {"os": os, "Optional": Optional, "In": [""], "Out": {}, "_": None, "_i1": "", "__builtins__": {},
             "profile": "smoke", "seed": 0, "results_dir": "results", "device": "auto",
             **{name: o.default for name, o in ch.options.items()}, **{name: None for name in ch.params}}
    scope.update(values)
    return scope


def test_an_unknown_parameter_is_refused_naming_the_closest():
    from thesislib.profiles import resolve_scope

    with pytest.raises(ValueError, match="seeed is not a parameter of 06_vehicle_distances; did you mean seed?"):
        resolve_scope("06_vehicle_distances", _scope("06_vehicle_distances", seeed=3))
    with pytest.raises(ValueError, match="run_pixels is not a parameter .*did you mean runs_pixels"):
        resolve_scope("06_vehicle_distances", _scope("06_vehicle_distances", run_pixels=2))
    params = resolve_scope("06_vehicle_distances", _scope("06_vehicle_distances", seed=4, runs_pixels=1))
    assert params["seed"] == 4 and params["runs_pixels"] == 1 and params["epochs_pixels"] == 2
    with pytest.raises(ValueError, match="the scope lacks"):
        resolve_scope("01_graph_metrics", {"profile": "smoke"})


def test_options_are_checked_with_the_parameters():
    from thesislib.profiles import resolve_scope

    params = resolve_scope("03_relationship_models", _scope("03_relationship_models"))
    assert params["data_dir"] == "data/binpicking" and params["data_source"] == "simulated" and params["data_root"] is None
    with pytest.raises(ValueError, match="data_dir must be a non-empty path, got ''"):
        resolve_scope("09_picking_order", _scope("09_picking_order", data_dir=""))
    with pytest.raises(ValueError, match="data_source must be one of simulated, vmrd, coco; got 'kitti'"):
        resolve_scope("03_relationship_models", _scope("03_relationship_models", data_source="kitti"))


def test_constraints_name_their_parameters():
    from thesislib.profiles import Chapter, Constraint, Param

    with pytest.raises(ValueError) as error:
        resolve_notebook("03_relationship_models", "smoke", rgbd_runs=3, runs=2)
    message = str(error.value)
    assert message.endswith("got rgbd_runs=3, runs=2")  # not every name that contains "runs"
    with pytest.raises(ValueError, match="a constraint names parameters it has not"):
        Chapter(notebook="x", title="x", params={"a": Param(int, smoke=1, book=1, full=1, help="a")}, metrics={},
                thesis_chapter=3, constraints=(Constraint(lambda p: True, "b must be small", ("b",)),))


def test_listing_the_chapters_imports_no_torch_and_no_pybullet():
    import subprocess
    import sys

    code = ("import sys; from thesislib.profiles import chapters; chapters(); "
            "print(sorted(m for m in ('torch', 'pybullet', 'torchvision') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]" and "pybullet build time" not in out.stdout + out.stderr


def test_simulating_modules_print_no_banner():
    """PyBullet's build-time banner (on standard error) opened every page that simulates."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import thesislib.binpicking.sim.scenes, thesislib.traffic.sim.scene"],
                         capture_output=True, text=True, check=True)
    assert "pybullet build time" not in out.stdout + out.stderr
