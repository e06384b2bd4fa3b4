"""``workers`` from the machine (:mod:`thesislib.machine`): the cores this process may use, capped by
memory; an explicit value still wins and is checked; ``detector_threads`` follows, at most the
workers shared among the detectors; neither makes a run custom, and the results file records them."""

import pytest

from thesislib import machine
from thesislib.profiles import PROFILES, chapter, chapters
from thesislib.results import Run, custom_changes

WITH_WORKERS = [n for n, c in chapters().items() if "workers" in c.params]


def test_the_workers_are_the_cores_capped_by_memory():
    assert machine.machine_workers(500, n_cores=8, memory_mib=16_000) == 8
    assert machine.machine_workers(500, n_cores=8, memory_mib=1_600) == 3  # 3 x 500 MiB fit, 4 do not
    assert machine.machine_workers(500, n_cores=8, memory_mib=100) == 1  # at least one
    with pytest.raises(ValueError, match="peak_mib"):
        machine.machine_workers(0)


def test_the_cores_are_this_processs_and_memory_is_read_from_meminfo(monkeypatch, tmp_path):
    monkeypatch.setattr(machine.os, "sched_getaffinity", lambda pid: {0, 3, 5}, raising=False)
    assert machine.cores() == 3
    monkeypatch.delattr(machine.os, "sched_getaffinity")
    monkeypatch.setattr(machine.os, "cpu_count", lambda: 6)
    assert machine.cores() == 6
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       8000000 kB\nMemAvailable:    2097152 kB\n")
    assert machine.available_mib(str(meminfo)) == 2048.0
    assert machine.available_mib(str(tmp_path / "none")) is None or machine.available_mib(str(tmp_path / "none")) > 0


@pytest.mark.parametrize("notebook", WITH_WORKERS)
def test_every_chapters_workers_come_from_the_machine_and_an_explicit_value_wins(notebook, monkeypatch):
    ch = chapter(notebook)
    monkeypatch.setattr(machine, "cores", lambda: 5)
    monkeypatch.setattr(machine, "available_mib", lambda: 1e9)
    for profile in PROFILES:
        assert ch.params["workers"].from_machine(profile)
        assert ch.resolve(profile)["workers"] == 5
        assert ch.resolve(profile, workers=3)["workers"] == 3
        peak = ch.params["workers"].smoke if profile == "smoke" else getattr(ch.params["workers"], profile)
        monkeypatch.setattr(machine, "available_mib", lambda: 2.5 * peak.peak_mib)
        assert ch.resolve(profile)["workers"] == 2  # two workers' peaks fit, three do not
        monkeypatch.setattr(machine, "available_mib", lambda: 1e9)
    with pytest.raises(ValueError, match="workers"):
        ch.resolve("smoke", workers=0)
    assert "capped by memory" in ch.params["workers"].help
    assert "# " + ch.params["workers"].help + "; None: from this machine" in ch.parameters_cell()


def test_many_cores_stay_within_the_bound_of_workers(monkeypatch):
    monkeypatch.setattr(machine, "cores", lambda: 200)
    monkeypatch.setattr(machine, "available_mib", lambda: 1e9)
    assert chapter("02_bin_scenes").resolve("book")["workers"] == 64


def test_detector_threads_are_the_cores_at_most_the_workers_shared_among_the_detectors(monkeypatch):
    ch = chapter("03_relationship_models")
    monkeypatch.setattr(machine, "available_mib", lambda: 1e9)
    monkeypatch.setattr(machine, "cores", lambda: 4)
    # at most the profile's own count (book: 2), so that more cores train the same detector
    assert ch.resolve("book", rgbd_runs=0)["detector_threads"] == 2
    assert ch.resolve("smoke", rgbd_runs=0)["detector_threads"] == 1
    assert ch.resolve("book", rgbd_runs=1)["detector_threads"] == 2  # two detectors side by side
    assert ch.resolve("book", rgbd_runs=1, workers=3)["detector_threads"] == 1
    assert ch.resolve("book", rgbd_runs=0, workers=1)["detector_threads"] == 1
    assert ch.resolve("book", rgbd_runs=1, workers=1)["detector_threads"] == 1  # one at a time: allowed
    monkeypatch.setattr(machine, "cores", lambda: 1)
    assert ch.resolve("full")["workers"] == 1 and ch.resolve("full")["detector_threads"] == 1
    monkeypatch.setattr(machine, "cores", lambda: 4)
    assert ch.resolve("book", detector_threads=3, workers=3, rgbd_runs=0)["detector_threads"] == 3  # explicit wins
    with pytest.raises(ValueError, match="detector_threads times the detectors"):
        ch.resolve("book", detector_threads=2, workers=3, rgbd_runs=1)


@pytest.mark.parametrize("notebook", WITH_WORKERS)
def test_workers_make_no_run_custom(notebook, monkeypatch):
    monkeypatch.setattr(machine, "cores", lambda: 4)
    monkeypatch.setattr(machine, "available_mib", lambda: 1e9)
    ch = chapter(notebook)
    for workers in (None, 1, 3):
        params = ch.resolve("book", workers=workers)
        # one worker leaves notebook 03's detector one thread, below book's 2: another detector, a custom run
        fewer_threads = {"detector_threads": 1} if workers == 1 and "detector_threads" in params else {}
        assert custom_changes(notebook, params) == fewer_threads, workers


def test_the_results_file_records_the_workers_and_detector_threads_used(tmp_path, monkeypatch):
    import json

    monkeypatch.setattr(machine, "cores", lambda: 2)
    ch = chapter("02_bin_scenes")
    params = {**ch.resolve("smoke", results_dir=str(tmp_path), workers=1), "data_dir": "data"}
    run = Run("02_bin_scenes", params)
    path = run.write({name: None for name in ch.metrics}, device="cpu")
    record = json.loads(path.read_text())
    assert record["params"]["workers"] == 1
    assert record["provenance"]["machine"]["workers"] == 1 and record["provenance"]["machine"]["cores"] == 2
    assert machine.record({"workers": 2, "detector_threads": 1, "seed": 0})["detector_threads"] == 1


def test_every_parameter_of_every_chapter_can_be_shown_at_every_profile():
    """The Reproduce page's profile tables show a value the machine decides by its rule: no
    parameter needs another's value to be shown (a Threads default would, to be computed)."""
    from thesislib.profiles import PROFILES, chapters

    for name, ch in chapters().items():
        for key, p in ch.params.items():
            for profile in PROFILES:
                shown = p.shown(profile)
                assert isinstance(shown, str) and shown, (name, key, profile)
    threads = chapters()["03_relationship_models"].params["detector_threads"]
    assert "workers" in threads.shown("book") and "2" in threads.shown("book")
