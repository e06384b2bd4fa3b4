"""Disjoint seed blocks (thesislib.profiles.SEED_BLOCKS): a ``full`` run reuses no seed of a ``book``
or ``smoke`` run, and every seed stays a valid input of the APIs it reaches.

For every notebook and profile, the seeds that its rules give (from its chapter's parameters at that
profile) are enumerated per kind of consumer: the notebook's own seed (``seed_everything``: python's,
numpy's legacy and torch's generators), the seeds of its jobs (read from the job specs that the
notebooks' own planners build, ``tools/plan_full.py``), the other generators' bases, the bin scenes
(``simulate_scene``), the traffic data sets and their frames, the sequence sets and their traffic. For
each consumer, the union over the notebooks at ``full`` must be disjoint from the union at ``book``
and at ``smoke``. The rules that are not read from a planner are written here once, and
``test_the_rules_here_are_the_codes`` checks that the code still says them.
"""

import importlib.util
from pathlib import Path

import pytest

from thesislib.arguments import parse_counts
from thesislib.profiles import PROFILES, SEED_BLOCKS, SEED_LIMIT, chapters, resolve_notebook

ROOT = Path(__file__).resolve().parents[1]
INT64 = 2 ** 63  # numpy's int64 (the data sets store their scenes' and frames' seeds so), torch's generators
SEQUENCE_SETS = 2 ** 40  # the largest seed thesislib.traffic.sim.sequences.generate_sequences takes
SEQUENCE_STRIDE = 1000  # traffic k of a sequence set of seed d: d * 1000 + k (thesislib.traffic.sim.sequences)
NOISE_LEVELS = 9  # notebook 06's sweep: k_noise 0, 0.05, ..., 0.4, level i drawn from seed + i

# each consumer: the largest seed it takes (exclusive), and what it is
CONSUMERS = {
    "notebook": (SEED_LIMIT, "seed_everything: random.seed, np.random.seed (< 2**32), torch.manual_seed"),
    "jobs": (INT64, "the jobs' seeds: torch.manual_seed, torch.Generator, np.random.default_rng"),
    "generators": (INT64, "other np.random.default_rng bases: sweeps, examples, evaluation noise, targets"),
    "bin_scenes": (INT64, "simulate_scene seeds (stored as int64)"),
    "traffic_datasets": (INT64, "the frame data sets' seeds"),
    "traffic_frames": (INT64, "simulate_frame seeds (stored as int64)"),
    "sequence_sets": (SEQUENCE_SETS + 1, "generate_sequences seeds (at most 2**40)"),
    "traffic": (INT64, "simulate_traffic seeds (at most 2**63 - 1)"),
}


def _planners():
    spec = importlib.util.spec_from_file_location("plan_full", ROOT / "tools" / "plan_full.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.PLANNERS


def _spec_seeds(value, out: set) -> set:
    """Every integer stored under a key naming a seed (``seed``, ``val_seed``, ``eval_seed``, ...)."""
    if isinstance(value, dict):
        for key, v in value.items():
            if "seed" in key and isinstance(v, int) and not isinstance(v, bool):
                out.add(v)
            else:
                _spec_seeds(v, out)
    elif isinstance(value, (list, tuple)):
        for v in value:
            _spec_seeds(v, out)
    return out


def _scenes(seed: int, count: int, offset: int = 0) -> set:
    from thesislib.binpicking.sim.dataset import SEED_STRIDE

    return {seed * SEED_STRIDE + offset + k for k in range(count)}


def _frames(data_seed: int, count: int) -> set:
    from thesislib.traffic.sim.frames import SEED_STRIDE

    return {data_seed * SEED_STRIDE + k for k in range(count)}


def _rules(notebook: str, p: dict) -> dict[str, set]:
    """The seeds of ``notebook``'s rules at its resolved parameters ``p``, per consumer (besides its
    jobs', which the planners give)."""
    s = p["seed"]
    if notebook == "01_graph_metrics":  # detector_sweep: the miss sweep from seed, the hallucination sweep from seed + 1
        return {"generators": {s, s + 1}}
    if notebook == "02_bin_scenes":  # scene k of a data set: seed * 1000000 + k; the lifted scenes the same
        return {"bin_scenes": _scenes(s, p["n_scenes"]) | _scenes(s, p["n_physical"])}
    if notebook == "03_relationship_models":  # the data sets (notebook 02's), the lift scenes (data seed seed + 1),
        timing = {s * 1_000_000 + 900_000 + n for n in parse_counts(p["timing_objects"])}  # the timing scenes
        return {"bin_scenes": _scenes(s, p["n_scenes"]) | _scenes(s + 1, p["n_physical"]) | timing}
    if notebook == "04_projection_invariance":  # nb.rng
        return {"generators": {s}}
    if notebook == "05_spherical_disks":  # the example caps (the runs' caps are in their jobs)
        return {"generators": {s + 99}}
    if notebook == "06_vehicle_distances":  # the data sets 3 * seed + j; test noise seed, the sweep's levels seed + i
        sets = {3 * s + j: n for j, n in enumerate((p["n_train_frames"], p["n_val_frames"], p["n_test_frames"]))}
        return {"traffic_datasets": set(sets), "traffic_frames": set().union(*(_frames(d, n) for d, n in sets.items())),
                "generators": {s + i for i in range(NOISE_LEVELS)}}
    if notebook == "07_spherical_distances":  # the pools and test sets (view_datasets); test noise seed + 17
        from thesislib.traffic.views.modules import view_datasets

        sets = view_datasets(p).values()
        return {"traffic_datasets": {d for _, _, d in sets}, "traffic_frames": set().union(*(_frames(d, n) for _, n, d in sets)),
                "generators": {s, s + 17}}
    if notebook == "08_close_calls":  # the sequence sets 3 * seed + j, traffic k of set d: d * 1000 + k; box noise
        sets = {3 * s + j: n for j, n in enumerate((p["n_train_sequences"], p["n_val_sequences"], p["n_test_sequences"]))}
        return {"sequence_sets": set(sets), "generators": {s},
                "traffic": {d * SEQUENCE_STRIDE + k for d, n in sets.items() for k in range(n)}}
    if notebook == "09_picking_order":  # notebook 03's scenes at its seed (the picking and calibration scenes among
        upstream = resolve_notebook("03_relationship_models", p["profile"], seed=s)  # them); targets from [seed, scene]
        return {"bin_scenes": _scenes(s, upstream["n_scenes"]), "generators": {s}}
    raise AssertionError(f"no seed rules for {notebook}: add them to this test's table")


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict:
    """``{profile: {notebook: {consumer: seeds}}}`` at every profile's parameters."""
    planners, data = _planners(), tmp_path_factory.mktemp("data")
    out = {}
    for profile in PROFILES:
        out[profile] = {}
        for notebook, chapter in chapters().items():
            p = resolve_notebook(notebook, profile)
            if "data_dir" in chapter.options:
                p["data_dir"] = str(data)
            found = {"notebook": {p["seed"]}, **_rules(notebook, p)}
            if notebook in planners:
                jobs, _ = planners[notebook](p, data)
                found["jobs"] = set().union(*(_spec_seeds(job.spec, set()) for job in jobs))
                assert found["jobs"], notebook
            assert set(found) <= set(CONSUMERS), notebook
            out[profile][notebook] = found
    return out


def _union(by_notebook: dict, consumer: str) -> set:
    return set().union(*(found.get(consumer, set()) for found in by_notebook.values()))


def test_smoke_and_book_keep_their_seeds_and_full_has_its_own_block():
    assert SEED_BLOCKS["smoke"] == SEED_BLOCKS["book"] == 0  # their results do not change
    assert 0 < SEED_BLOCKS["full"] < SEED_LIMIT == 2 ** 32
    for notebook in chapters():
        assert {p: resolve_notebook(notebook, p)["seed"] for p in PROFILES} == SEED_BLOCKS


def test_every_notebook_has_seed_rules(seeds):
    assert set(seeds["full"]) == set(chapters())
    with_jobs = {n for n, found in seeds["full"].items() if "jobs" in found}
    assert with_jobs == {n for n, ch in chapters().items() if ch.jobs}


@pytest.mark.parametrize("consumer", sorted(CONSUMERS))
def test_full_reuses_no_seed_of_book_or_smoke(seeds, consumer):
    full = _union(seeds["full"], consumer)
    assert full, consumer
    for profile in ("book", "smoke"):
        shared = full & _union(seeds[profile], consumer)
        assert not shared, f"{consumer}: full shares {len(shared)} seeds with {profile}, e.g. {sorted(shared)[:5]}"


@pytest.mark.parametrize("consumer", sorted(CONSUMERS))
def test_every_seed_is_a_valid_input_of_what_it_reaches(seeds, consumer):
    limit, what = CONSUMERS[consumer]
    for profile in PROFILES:
        for notebook, found in seeds[profile].items():
            values = found.get(consumer, set())
            assert all(isinstance(v, int) and 0 <= v < limit for v in values), \
                f"{notebook} at {profile}: a seed of {what} outside [0, {limit}): {max(values)}"


def test_the_blocks_hold_with_room_to_spare(seeds):
    """Book's and smoke's additive seeds (runs, caps, pilots, generators) stay far below full's block,
    so a book run with more runs than its profile's still keeps clear of it."""
    block = SEED_BLOCKS["full"]
    for profile in ("book", "smoke"):
        for consumer in ("notebook", "jobs", "generators", "traffic_datasets", "sequence_sets"):
            assert max(_union(seeds[profile], consumer)) < block // 10, (profile, consumer)


def test_the_rules_here_are_the_codes():
    """The rules that this test writes out (not read from a planner) are still those of the code."""
    def cells(name):
        import json

        nb = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text())
        return "".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code")

    source = lambda path: (ROOT / "thesislib" / path).read_text()
    expected = {
        cells("01_graph_metrics"): ['detector_sweep(params["seed"], ', 'detector_sweep(params["seed"] + 1, '],
        cells("02_bin_scenes"): ['generate_dataset(data_root, params["n_scenes"], seed=params["seed"]',
                                 'simulate_scene(params["seed"] * 1_000_000 + k'],
        source("binpicking/sim/dataset.py"): ["seed * SEED_STRIDE + index * SHARD_SIZE + k"],
        source("binpicking/relations/evaluation.py"): ['params["seed"] + 1,',
                                                       'params["seed"] * 1_000_000 + 900_000 + n'],
        cells("04_projection_invariance"): ["rng = nb.rng"],
        cells("05_spherical_disks"): ['np.random.default_rng(params["seed"] + 99)'],
        cells("06_vehicle_distances"): ['seed=3 * params["seed"] + k', "levels = np.round(np.arange(0, 0.4001, 0.05), 2)"],
        source("traffic/distance/evaluation.py"): ["seed + i"],
        source("traffic/sim/frames.py"): ["seed * SEED_STRIDE + index * FRAMES_PER_SHARD + k"],
        source("traffic/views/report.py"): ['seed=params["seed"] + 17'],
        source("traffic/close_calls/experiment.py"): ['seed=3 * params["seed"] + k'],
        source("traffic/sim/sequences.py"): ["seed * 1000 + index", '("seed", seed, 0, 2 ** 40)'],
        source("binpicking/picking/episodes.py"): ['np.random.default_rng([spec["seed"], scene_seed])'],
        source("reproducibility.py"): ["np.random.seed(seed % 2**32)"],
    }
    for text, needles in expected.items():
        for needle in needles:
            assert needle in text, f"the seed rule {needle!r} moved: update tests/test_seed_blocks.py"
    assert len(list(range(NOISE_LEVELS))) == len([round(0.05 * i, 2) for i in range(9)])
