"""Notebook 09's picking episodes as jobs (:mod:`thesislib.jobs`): a job plays every policy on a
few of notebook 03's test scenes, so that the episodes run side by side here, or on a cluster.

:func:`episode_jobs` cuts the picking scenes of each family into jobs of ``scenes_per_job``;
:func:`episodes_job` builds each scene again from its seed (and checks it against notebook 03's
label), draws its target from a generator seeded by the notebook's seed and the scene's (so a
scene's target does not depend on which job plays it, nor on the scenes before it), and plays
every policy on it, a learned policy once per model run (notebook 03's main runs, read from their
job folders). A removal is unnecessary when its object does not move as the target is lifted at
once in the start scene (:func:`~thesislib.binpicking.picking.simulation.movers`: the physical label, by which
the oracle, too, can remove what need not go). :func:`gather` puts the episodes of all jobs back in scene order.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from ...results import resolve_results_dir
from ..pipeline import model_of, run_scores, trained_detector
from ..sim.dataset import SEED_STRIDE
from ..sim.scenes import SceneConfig
from .policies import LEARNED
from .simulation import Episode, Perception, PickingConfig, PickingScene, choose_target, movers, run_episode


def _learned(policy: str) -> str | None:
    kind = policy.removesuffix("_closed")
    return kind if kind in LEARNED else None


def episodes_job(spec: dict) -> dict:
    """The episodes of the scenes ``spec["scenes"]`` (``[family, index]`` in notebook 03's data
    sets) for every policy of ``spec["policies"]``: ``spec["detector"]`` (a
    :func:`~thesislib.binpicking.pipeline.detector_spec`) and its job folder ``spec["records"]``,
    ``spec["runs"]`` (per learned model, the job folders and settings of its runs), ``spec["seed"]``
    (notebook 03's), ``spec["picking"]`` (:class:`PickingConfig` fields) and ``spec["device"]``.

    Returns ``episodes`` (one list per scene: ``[policy, run, episode fields]`` for every policy and
    run) and ``scenes`` (each scene's seed, target, objects, objects to clear and difficulty tags,
    or ``None`` when nothing in it is obstructed)."""
    from ...jobs import read_output
    from ...reproducibility import choose_device

    device = choose_device(spec["device"])
    records = read_output(resolve_results_dir(spec["records"]))
    info, labels = records["info"], records["labels"]
    detector = trained_detector(spec["detector"], info, device)  # the weights notebook 03's models learned on
    perceptions = {}
    for kind, runs in spec["runs"].items():
        for k, (folder, settings) in enumerate(runs):
            out = read_output(resolve_results_dir(folder))
            perceptions[(kind, k)] = Perception(detector, model_of(out, settings, device), info["score_threshold"],
                                                run_scores(out)["pred"]["threshold"], spec["detector"]["image_size"])
    picking, played, scenes = PickingConfig(**spec["picking"]), [], []
    for family, index in spec["scenes"]:
        scene_seed = spec["seed"] * SEED_STRIDE + index
        scene = PickingScene.make(scene_seed, SceneConfig(family=family, image_size=spec["detector"]["image_size"]))
        label = labels[family][index]
        if not (np.allclose(scene.scene.boxes, label["boxes"]) and np.array_equal(scene.scene.edges.reshape(-1, 2),
                                                                                 np.reshape(label["edges"], (-1, 2)))):
            raise RuntimeError(f"scene {scene_seed} did not build again as notebook 03 scored it")
        target = choose_target(scene, np.random.default_rng([spec["seed"], scene_seed]))
        if target is None:
            played.append([])
            scenes.append(None)
            continue
        needed = movers(scene, target, picking)  # what moves when the target is lifted at once
        scenes.append({"family": family, "seed": scene_seed, "target": target, "objects": scene.scene.n,
                       "must_clear": len(scene.graph.must_clear_before(target)), "lift_movers": len(needed),
                       **scene.difficulty(target)})
        played.append([[policy, k, run_episode(scene, target, policy, picking, perceptions.get((kind, k)),
                                               needed).as_dict()]
                       for policy in spec["policies"] for kind in [_learned(policy)]
                       for k in range(len(spec["runs"][kind]) if kind else 1)])
    return {"episodes": played, "scenes": scenes}


def episode_jobs(upstream: dict, detector_job, runs: dict, scenes: int, policies: list[str], picking: PickingConfig,
                 device: str, root, scenes_per_job: int = 6) -> list:
    """Notebook 09's episodes as jobs: the first ``scenes`` test scenes of each family of notebook
    03's resolved parameters ``upstream``, ``scenes_per_job`` to a job; ``runs``: notebook 03's main
    runs ``{(family, kind, k): Job}`` whose models perceive (the family's own)."""
    from ...jobs import Job, relative

    first = upstream["n_scenes"] - upstream["n_test"]
    jobs = []
    for family in upstream["families"].split(","):
        learned = {kind: [[relative(job.folder(root)), job.spec["settings"]] for (f, kd, _), job in runs.items()
                          if f == family and kd == kind] for kind in LEARNED}
        indices = list(range(first, first + scenes))
        for start in range(0, len(indices), scenes_per_job):
            jobs.append(Job(episodes_job, {
                "scenes": [[family, i] for i in indices[start:start + scenes_per_job]], "policies": list(policies),
                "detector": detector_job.spec, "records": relative(detector_job.folder(root)), "runs": learned,
                "seed": int(upstream["seed"]), "picking": asdict(picking), "device": device}))
    return jobs


def gather(outputs: list[dict], policies: list[str], model_runs: int) -> tuple[dict, list[dict], int]:
    """The episodes of all jobs in scene order: per policy, one list of episodes per model run (one
    list for a policy without a model); each played scene's information; the scenes skipped."""
    runs_of = {p: [[] for _ in range(model_runs if _learned(p) else 1)] for p in policies}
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
