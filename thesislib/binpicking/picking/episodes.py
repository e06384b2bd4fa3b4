"""Notebook 09's picking episodes as jobs (:mod:`thesislib.jobs`): a job plays every policy on a
few of notebook 03's test scenes, so that the episodes run side by side here, or on a cluster.

:func:`episode_jobs` cuts the picking scenes of each family into jobs of ``scenes_per_job``;
:func:`episodes_job` builds each scene again from its seed (and checks it against notebook 03's
label), draws up to ``targets_per_scene`` targets from a generator seeded by the notebook's seed
and the scene's (one on a cycle first where the scene has one: :func:`~.simulation.choose_targets`;
a scene's targets do not depend on which job plays it, nor on the scenes before it), and plays
every policy on each, a learned policy once per model run (notebook 03's main runs, read from their
job folders). A removal is unnecessary when its object does not move as the target is lifted at
once in the start scene (:func:`~thesislib.binpicking.picking.simulation.movers`: the physical label, by which
the oracle, too, can remove what need not go). :func:`gather` puts the episodes of all jobs back in scene order.

The notebook's steps: :func:`read_models` (notebook 03's detector and main runs, read from their job
folders or run there), :func:`calibrate` (the baseline's threshold matched to the GN's removals,
:func:`match_removals`) and :func:`play` (the episodes, :class:`Played`). Notebook 03's main runs
are keyed ``(family, kind, k)`` by :func:`~thesislib.binpicking.pipeline.main_runs`; those keys are
read in this module only (:func:`read_models`, :func:`episode_jobs`, :func:`match_removals`), and the
notebook sees nested dicts, ``models[family][kind][k]``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ...results import from_repo_root
from ..pipeline import model_of, run_scores, trained_detector
from ..sim.dataset import SEED_STRIDE
from ..sim.scenes import SceneConfig
from .clusters import scene_clusters
from .dose import CONDITIONS, draw_seed, edge_f1, perturb
from .policies import LEARNED, learned_model
from .removal import removal_order
from .simulation import (Episode, Perception, PickingConfig, PickingScene, choose_targets, matched_threshold, movers,
                         outcomes, planned_removals, run_episode)



def _perceptions(spec: dict, device) -> tuple[dict, dict]:
    """The detector job's records and one :class:`Perception` per learned model and run of
    ``spec["runs"]``, at the edge threshold notebook 03 chose on its validation scenes, or at
    ``spec["matched"][kind][k]`` for the matched policies."""
    from ...jobs import read_output

    records = read_output(from_repo_root(spec["records"]))
    info = records["info"]
    detector = trained_detector(spec["detector"], info, device)  # the weights notebook 03's models learned on
    perceptions = {}
    for kind, runs in spec["runs"].items():
        for k, (folder, settings) in enumerate(runs):
            out = read_output(from_repo_root(folder))
            perceptions[(kind, k)] = Perception(detector, model_of(out, settings, device), info["score_threshold"],
                                                run_scores(out)["pred"]["threshold"], spec["detector"]["image_size"])
    for kind, thresholds in spec.get("matched", {}).items():
        for k, t in enumerate(thresholds):
            base = perceptions[(kind, k)]
            perceptions[(f"{kind}_matched", k)] = Perception(base.detector, base.model, base.score_threshold, t,
                                                             base.image_size)
    return records, perceptions


def _picking_scene(spec: dict, labels: dict, family: str, index: int) -> tuple[PickingScene, list[int]]:
    """Scene ``index`` of ``family`` built again from its seed, checked against notebook 03's label,
    and its targets, up to ``spec["targets_per_scene"]`` (:func:`~.simulation.choose_targets`; none:
    nothing in it is obstructed)."""
    scene_seed = spec["seed"] * SEED_STRIDE + index
    scene = PickingScene.make(scene_seed, SceneConfig(family=family, image_size=spec["detector"]["image_size"]))
    label = labels[family][index]
    if not (np.allclose(scene.scene.boxes, label["boxes"]) and np.array_equal(scene.scene.edges.reshape(-1, 2),
                                                                             np.reshape(label["edges"], (-1, 2)))):
        raise RuntimeError(f"scene {scene_seed} did not build again as notebook 03 scored it")
    return scene, choose_targets(scene, np.random.default_rng([spec["seed"], scene_seed]),
                                 spec.get("targets_per_scene", 1))


def episodes_job(spec: dict) -> dict:
    """The episodes of the scenes ``spec["scenes"]`` (``[family, index]`` in notebook 03's data
    sets) for every policy of ``spec["policies"]``: ``spec["detector"]`` (a
    :func:`~thesislib.binpicking.pipeline.detector_spec`) and its job folder ``spec["records"]``,
    ``spec["runs"]`` (per learned model, the job folders and settings of its runs), ``spec["seed"]``
    (notebook 03's), ``spec["picking"]`` (:class:`PickingConfig` fields) and ``spec["device"]``.

    Returns ``episodes`` (one list per scene: ``[policy, run, episode fields]`` for every policy and
    run) and ``scenes`` (each scene's seed, target, objects, objects to clear and difficulty tags,
    or ``None`` when nothing in it is obstructed)."""
    from ...reproducibility import choose_device

    records, perceptions = _perceptions(spec, choose_device(spec["device"]))
    picking, played, scenes = PickingConfig(**spec["picking"]), [], []
    for family, index in spec["scenes"]:
        scene, targets = _picking_scene(spec, records["labels"], family, index)
        if not targets:
            played.append([])
            scenes.append(None)
        for target in targets:
            needed = movers(scene, target, picking)  # what moves when the target is lifted at once
            visual = scene.graph.must_clear_before(target)
            scenes.append({"family": family, "seed": scene.seed, "target": target, "objects": scene.scene.n,
                           "must_clear": len(visual), "lift_movers": len(needed),
                           "movers_outside_graph": len(needed - visual), "graph_outside_movers": len(visual - needed),
                           **scene.difficulty(target)})
            played.append([[policy, k, run_episode(scene, target, policy, picking, perceptions.get((kind, k)),
                                                   needed).as_dict()]
                           for policy in spec["policies"] for kind in [learned_model(policy)]
                           for k in range(len(spec["runs"][kind.removesuffix("_matched")]) if kind else 1)])
    return {"episodes": played, "scenes": scenes}


def dose_job(spec: dict) -> dict:
    """The dose–response episodes (:mod:`~.dose`) of the scenes ``spec["scenes"]``, as
    :func:`episodes_job` takes its spec, with ``spec["rates"]`` and no models: per episode (a
    scene and one of its targets), the scene's seed, the target, the oracle's episode and, for each
    condition of :data:`~.dose.CONDITIONS` and each rate, ``[region,
    error, rate, F1 of the perturbed graph, whether its plan differs from the oracle's, episode
    fields]`` (``None`` where nothing is obstructed). A plan equal to the oracle's reuses the
    oracle's episode: an episode is a function of its plan."""
    from ...jobs import read_output

    labels = read_output(from_repo_root(spec["records"]))["labels"]
    picking, played = PickingConfig(**spec["picking"]), []
    for family, index in spec["scenes"]:
        scene, targets = _picking_scene(spec, labels, family, index)
        if not targets:
            played.append(None)
        played += [_doses(spec, scene, target, picking) for target in targets]
    return {"dose": played}


def _doses(spec: dict, scene: PickingScene, target: int, picking: PickingConfig) -> dict:
    """One episode's dose–response (:func:`dose_job`): the oracle's episode and every condition's."""
    needed = movers(scene, target, picking)
    oracle = run_episode(scene, target, "oracle", picking, needed=needed)
    plan = removal_order(scene.graph, target, scene._visible)
    rows = []
    for c, (region, error) in enumerate(CONDITIONS):
        for rate in spec["rates"]:
            graph = perturb(scene.graph, target, region, error, rate,
                            np.random.default_rng(draw_seed(spec["seed"], scene.config.family, scene.seed, target, c)))
            changed = removal_order(graph, target, scene._visible) != plan
            episode = run_episode(scene, target, "oracle", picking, needed=needed, graph=graph) if changed else oracle
            rows.append([region, error, rate, edge_f1(scene.scene.boxes, scene.graph, graph), changed,
                         episode.as_dict()])
    return {"family": scene.config.family, "seed": scene.seed, "target": int(target), "oracle": oracle.as_dict(),
            "doses": rows}


def calibration_job(spec: dict) -> dict:
    """The removals each learned model's open-loop plan would make at each edge threshold of
    ``spec["thresholds"]`` on the scenes ``spec["scenes"]`` (notebook 03's validation scenes), as
    :func:`episodes_job` takes its spec: ``removals`` ``{kind: (runs, scenes, thresholds)}``
    over the scenes with a target (:func:`~thesislib.binpicking.picking.simulation.planned_removals`;
    no physics after the render)."""
    from ...reproducibility import choose_device

    records, perceptions = _perceptions(spec, choose_device(spec["device"]))
    picking = PickingConfig(**spec["picking"])
    removals = {kind: [[] for _ in runs] for kind, runs in spec["runs"].items()}
    for family, index in spec["scenes"]:
        scene, targets = _picking_scene(spec, records["labels"], family, index)
        for target in targets:
            for kind, runs in spec["runs"].items():
                for k in range(len(runs)):
                    removals[kind][k].append(planned_removals(scene, target, perceptions[(kind, k)],
                                                              spec["thresholds"], picking))
    return {"family": spec["scenes"][0][0], "removals": removals}


def match_removals(outputs: list[dict], scores: dict, thresholds, model_runs: int) -> tuple[dict, dict]:
    """The baseline's edge threshold of each run and family that plans as many removals on the
    validation scenes as the GN's run of the same seed at its own threshold (notebook 03's, chosen
    for F1), from the outputs of the jobs of :func:`calibration_job` (``scores``: notebook 03's
    :func:`~thesislib.binpicking.pipeline.run_scores` by ``(family, kind, k)``).

    Returns ``{family: {"baseline": [threshold of run k]}}`` (``episode_jobs``'s ``matched``) and
    the summary ``{family: {"episodes", "<kind>_threshold", "<kind>_removals", "matched_threshold",
    "matched_removals"}}``, the removals being each run's mean planned removals on those scenes."""
    grid = [float(t) for t in thresholds]
    removals = {}
    for out in outputs:
        for kind, runs in out["removals"].items():
            mine = removals.setdefault(out["family"], {}).setdefault(kind, [[] for _ in runs])
            for k, r in enumerate(runs):
                mine[k] += r
    matched, summary = {}, {}
    for family, by_kind in removals.items():
        own = {kind: [scores[(family, kind, k)]["pred"]["threshold"] for k in range(model_runs)] for kind in by_kind}
        mean_at = lambda kind, k, t: float(np.mean(np.asarray(by_kind[kind][k], float)[:, grid.index(t)]))
        goal = [mean_at("gn", k, own["gn"][k]) for k in range(model_runs)]
        chosen = [matched_threshold(by_kind["baseline"][k], grid, goal[k], own["baseline"][k]) for k in range(model_runs)]
        matched[family] = {"baseline": chosen}
        summary[family] = {"episodes": len(by_kind["gn"][0]),
                           **{f"{kind}_threshold": own[kind] for kind in by_kind},
                           **{f"{kind}_removals": [mean_at(kind, k, own[kind][k]) for k in range(model_runs)]
                              for kind in by_kind},
                           "matched_threshold": chosen,
                           "matched_removals": [mean_at("baseline", k, chosen[k]) for k in range(model_runs)]}
    return matched, summary


def episode_jobs(upstream: dict, detector_job, runs: dict, scenes: int, policies: list[str], picking: PickingConfig,
                 device: str, root, scenes_per_job: int = 6, split: str = "test", matched: dict | None = None,
                 thresholds=None, rates=None, targets_per_scene: int = 1) -> list:
    """Notebook 09's episodes as jobs: the first ``scenes`` test scenes of each family of notebook
    03's resolved parameters ``upstream`` (``split="val"``: its validation scenes, as
    jobs of :func:`calibration_job` at the edge ``thresholds``), ``scenes_per_job`` to a job; ``runs``:
    notebook 03's main runs ``{(family, kind, k): Job}`` whose models perceive (the family's own);
    ``matched``: per family, ``{kind: [threshold of run k]}`` of the matched policies; ``rates``: the
    dose–response's jobs (:func:`dose_job`) at those rates instead, with no models;
    ``targets_per_scene``: the episodes of each scene (:func:`_picking_scene`)."""
    from ...jobs import Job, relative

    first = upstream["n_scenes"] - upstream["n_test"] - (upstream["n_val"] if split == "val" else 0)
    jobs = []
    for family in upstream["families"].split(","):
        learned = {kind: [[relative(job.folder(root)), job.spec["settings"]] for (f, kd, _), job in runs.items()
                          if f == family and kd == kind] for kind in LEARNED}
        indices = list(range(first, first + scenes))
        for start in range(0, len(indices), scenes_per_job):
            spec = {"scenes": [[family, i] for i in indices[start:start + scenes_per_job]], "policies": list(policies),
                    "detector": detector_job.spec, "records": relative(detector_job.folder(root)), "runs": learned,
                    "seed": int(upstream["seed"]), "picking": asdict(picking), "device": device,
                    "targets_per_scene": int(targets_per_scene)}
            if split == "val":
                spec = {k: v for k, v in spec.items() if k != "policies"} | {"thresholds": [float(t) for t in thresholds]}
            elif rates is not None:
                spec = {k: v for k, v in spec.items() if k not in ("policies", "runs", "device")} | {
                    "rates": [float(r) for r in rates]}
            elif matched:
                spec["matched"] = matched[family]
            work = calibration_job if split == "val" else dose_job if rates is not None else episodes_job
            jobs.append(Job(work, spec))
    return jobs


def gather(outputs: list[dict], policies: list[str], model_runs: int) -> tuple[dict, list[dict], int]:
    """The episodes of all jobs in scene order: per policy, one list of episodes per model run (one
    list for a policy without a model); each played scene's information; the scenes skipped."""
    runs_of = {p: [[] for _ in range(model_runs if learned_model(p) else 1)] for p in policies}
    info, skipped = [], 0
    for out in outputs:
        for scene, played in zip(out["scenes"], out["episodes"]):
            if scene is None:
                skipped += 1
                continue
            info.append(scene)
            for policy, k, episode in played:
                runs_of[policy][k].append(Episode(**episode))
    return runs_of, info, skipped


UPSTREAM_KEYS = ("n_scenes", "n_test", "image_size", "iterations", "detector_iterations", "runs")


def upstream_metrics(upstream: dict) -> dict:
    """The results file's ``upstream``: notebook 03's parameters (``upstream``, resolved) that the
    picking scenes and models come from, :data:`UPSTREAM_KEYS`."""
    return {k: upstream[k] for k in UPSTREAM_KEYS}


@dataclass(frozen=True)
class UpstreamModels:
    """Notebook 03's detector and main runs as notebook 09 reads them: the detector's job and its
    ``detector`` summary (its key, whether it was read from its folder, its score threshold, ...),
    the relationship runs' jobs ``runs`` and held-out ``scores`` as
    :func:`~thesislib.binpicking.pipeline.main_runs` keys them (what :func:`episode_jobs` and
    :func:`match_removals` take), ``models[family][kind]`` (the results file's ``models``: per run,
    notebook 03's test F1 with the detector's and the ground truth's boxes, its edge threshold,
    whether it was read from notebook 03's job folder, and its job's key) and the ``seconds`` spent."""

    detector_job: object
    detector: dict
    runs: dict
    scores: dict
    models: dict
    seconds: float

    def detector_metrics(self) -> dict:
        """The results file's ``detector``: its key, whether it was cached, its score threshold."""
        return {k: self.detector[k] for k in ("key", "cached", "score_threshold")}


def read_models(upstream: dict, nb, model_runs: int) -> UpstreamModels:
    """Notebook 03's RGB detector and the first ``model_runs`` seeds of its main runs of every model
    and family (``upstream``: notebook 03's resolved parameters), as jobs of :mod:`thesislib.jobs`
    on the notebook ``nb``'s executor (``nb.data``: notebook 03's data folder, ``nb.jobs`` its job
    folders, ``nb.device``): read from their folders, or run there when missing (whether each run
    was read is taken before any of them runs). ``models`` lists the GN's runs first."""
    from ...jobs import Job, complete, run
    from ..pipeline import detector_job, detector_spec, main_runs

    start = time.perf_counter()
    detector = Job(detector_job, detector_spec(upstream, 3, nb.data))
    info = run([detector], nb.jobs, nb.executor, nb.device)[0]["info"]
    runs = main_runs(upstream, detector.folder(nb.jobs), runs=model_runs)
    was_done = {key: complete(job.folder(nb.jobs)) for key, job in runs.items()}
    outputs = run(list(runs.values()), nb.jobs, nb.executor, nb.device)
    scores = {key: run_scores(out) for key, out in zip(runs, outputs)}
    models = {}
    for key, held in sorted(scores.items(), key=lambda kv: kv[0][1] != "gn"):
        family, kind, _ = key
        models.setdefault(family, {}).setdefault(kind, []).append(
            {"test_f1_pred_boxes": held["pred"]["test_f1"], "test_f1_gt_boxes": held["gt"]["test_f1"],
             "edge_threshold": held["pred"]["threshold"], "cached": was_done[key], "key": runs[key].key()})
    return UpstreamModels(detector, info, runs, scores, models, round(time.perf_counter() - start, 1))


def calibrate(upstream: dict, models: UpstreamModels, params: dict, picking: PickingConfig, nb
              ) -> tuple[dict, dict, float]:
    """The baseline's edge threshold matched to the GN's removals (:func:`match_removals`) on the
    first ``params["calibration_scenes"]`` validation scenes of each family: each model's open-loop
    plan at every edge threshold of notebook 03's grid, from the first render only, as jobs of
    :func:`calibration_job` on ``nb``'s executor. Returns the matched thresholds (:func:`episode_jobs`'
    ``matched``), the results file's ``matching`` and the seconds spent."""
    from ...jobs import run
    from ..relations.training import THRESHOLDS

    start = time.perf_counter()
    planned = episode_jobs(upstream, models.detector_job, models.runs, params["calibration_scenes"], [], picking,
                           params["device"], nb.jobs, split="val", thresholds=THRESHOLDS,
                           targets_per_scene=params["targets_per_scene"])
    matched, summary = match_removals(run(planned, nb.jobs, nb.executor, nb.device), models.scores, THRESHOLDS,
                                      params["model_runs"])
    return matched, summary, round(time.perf_counter() - start, 1)


def play_doses(upstream: dict, models: UpstreamModels, params: dict, picking: PickingConfig, rates, nb
               ) -> tuple[list[dict], float]:
    """The dose–response episodes (:func:`dose_job`) on the same test scenes and targets as
    :func:`play`, as jobs on ``nb``'s executor: each played scene's output in scene order (scenes
    without an obstructed object left out) and the seconds spent."""
    from ...jobs import run

    start = time.perf_counter()
    planned = episode_jobs(upstream, models.detector_job, models.runs, params["n_scenes"], [], picking, params["device"],
                           nb.jobs, rates=rates, targets_per_scene=params["targets_per_scene"])
    scenes = [s for out in run(planned, nb.jobs, nb.executor, nb.device) for s in out["dose"] if s is not None]
    return scenes, round(time.perf_counter() - start, 1)


@dataclass(frozen=True)
class Played:
    """The episodes of every policy (:func:`gather`): ``runs_of[policy]`` one list of episodes per
    model run, ``info`` each played scene's information (the results file's ``episodes``), the
    scenes ``skipped`` without an obstructed object, and the ``seconds`` spent."""

    runs_of: dict
    info: list
    skipped: int
    seconds: float

    def outcomes(self, policy: str, key: str) -> np.ndarray:
        """``(runs, episodes)`` of one outcome of one policy (:func:`~.simulation.outcomes`)."""
        return outcomes(self.runs_of[policy], key)

    @property
    def clusters(self) -> np.ndarray:
        """Each episode's scene (:func:`scene_clusters`): a scene's targets are resampled whole."""
        return scene_clusters(self.info)

    def summary(self) -> str:
        """One line: the episodes per policy and run, the scenes skipped, the seconds, and the
        episodes that hold objects too hidden to be seen."""
        first = next(iter(self.runs_of.values()))[0] if self.runs_of else []
        hidden = [e.hidden for e in first]
        return (f"{len(self.info)} episodes per policy and model run ({self.skipped} scene(s) without an obstructed "
                f"object skipped), {self.seconds:.0f} s for {len(self.runs_of)} policies; "
                f"{sum(h > 0 for h in hidden)} episode(s) hold objects too hidden to be seen ({sum(hidden)} in all)")


def play(upstream: dict, models: UpstreamModels, params: dict, picking: PickingConfig, matched: dict, nb) -> Played:
    """Every policy of ``params["policies"]`` on the first ``params["n_scenes"]`` test scenes of each
    family (the matched policies at the ``matched`` thresholds of :func:`calibrate`), as jobs of
    :func:`episodes_job` on ``nb``'s executor, a few scenes each, and their episodes in scene order."""
    from ...jobs import run

    start = time.perf_counter()
    policies = params["policies"].split(",")
    planned = episode_jobs(upstream, models.detector_job, models.runs, params["n_scenes"], policies, picking,
                           params["device"], nb.jobs, matched=matched, targets_per_scene=params["targets_per_scene"])
    runs_of, info, skipped = gather(run(planned, nb.jobs, nb.executor, nb.device), policies, params["model_runs"])
    return Played(runs_of, info, skipped, round(time.perf_counter() - start, 1))
