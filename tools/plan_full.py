"""What a notebook's ``full`` run would submit, what is done, and what the rest would cost.

    python tools/plan_full.py 06_vehicle_distances      # make plan-full NB=06_vehicle_distances (or 03, 05, 07, 08, 09)
    python tools/plan_full.py 07 /tmp/other-data        # the jobs done under another data_dir

Lists the notebook's jobs at the ``full`` profile (:mod:`thesislib.jobs`; the same functions the
notebook calls build them), marks those whose folder under ``<data_dir>/jobs`` is complete, and
estimates the hours of the rest from the jobs of the same kind already done on this machine (their
seconds per unit of work: frame-epochs, sequence-epochs), one thread per job. It is an estimate for
this kind of machine; a GPU job's time is not measured here. The data sets the jobs read are named
by their content keys, so they need not exist yet.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _jobs_06(params, data):
    from thesislib.traffic import intersection_camera
    from thesislib.traffic.sim.frames import dataset_folder
    from thesislib.traffic.distance import planned_runs, run_work

    folder = lambda k: dataset_folder(data / "traffic", 3 * params["seed"] + k, intersection_camera(), 30.0,
                                      visible_fraction=False)
    one, two = planned_runs(params, (folder(0), params["n_train_frames"]), (folder(1), params["n_val_frames"]),
                            data / "jobs")
    return one + two, run_work


def _jobs_08(params, data):
    from thesislib.traffic import intersection_camera
    from thesislib.traffic.close_calls.pipeline import planned_seeds, seed_work
    from thesislib.traffic.sim.sequences import sequence_settings, sequences_folder

    camera = intersection_camera()
    traffic = {"flow_per_lane_h": params["flow_per_lane_h"], "risky_rate": params["risky_rate"]}
    settings = sequence_settings(params["seconds"], camera, **traffic)
    folder = lambda k: sequences_folder(data / "traffic", 3 * params["seed"] + k, settings)
    seeds = planned_seeds(params, (folder(0), params["n_train_sequences"]), (folder(1), params["n_val_sequences"]),
                          (camera.width, camera.height))
    return seeds, seed_work


def _jobs_05(params, data):
    from thesislib.spherical.chapters import parse_channels
    from thesislib.spherical.rpn import planned_runs, run_work

    channels = parse_channels(params["channels"])
    jobs = planned_runs(params, channels)
    for settings in ({"anywhere": True}, {"antialias": True}):  # the experiments beyond the thesis
        jobs += planned_runs(params, [params["extra_c"]], **settings)
    if params["extra_c"] not in channels:
        jobs += planned_runs(params, [params["extra_c"]])
    return jobs, run_work


def _jobs_07(params, data):
    from thesislib.traffic import intersection_camera
    from thesislib.traffic.sim.frames import dataset_folder
    from thesislib.traffic.sim.poses import PoseRanges
    from thesislib.traffic.views.modules import (learning_rates, pilot_runs, planned_view_runs, run_work,
                                                 trained_arms, view_datasets)

    sets = {name: (dataset_folder(data / "traffic", seed, intersection_camera(), 30.0, (PoseRanges(), poses),
                                  visible_fraction=False), n)
            for name, (poses, n, seed) in view_datasets(params).items()}
    pools = {"seen": sets["pool_seen"], "all": sets["pool_all"]}
    validation = {"seen": sets["val_seen"], "all": sets["val_all"]}
    arms = trained_arms(params)
    pilots = pilot_runs(params, arms, pools, validation)
    rates = {arm: learning_rates(params["lr_grid"])[0] for arm in arms}  # the runs' keys follow the pilot's choice
    return pilots + [job for _, job in planned_view_runs(params, rates, pools, validation)], run_work


def _jobs_03(params, data):
    from thesislib.binpicking import pipeline
    from thesislib.binpicking.report import ABLATION_VARIANTS
    from thesislib.jobs import Job

    variants = {"rgb": 3} | ({"rgbd": 4} if params["rgbd_runs"] else {})
    detectors = {v: Job(pipeline.detector_job, pipeline.detector_spec(params, c, data)) for v, c in variants.items()}
    folder = lambda v: detectors[v].folder(data / "jobs")
    main = pipeline.main_runs(params, folder("rgb"))
    runs = {None: params["ablation_runs"], "all": params["ablation_runs"]}
    ablation = pipeline.ablation_runs(params, folder("rgb"), ABLATION_VARIANTS, runs)
    rgbd = pipeline.main_runs(params, folder("rgbd"), params["rgbd_runs"], curves=False) if "rgbd" in detectors else {}
    learns = params["detection_runs"] + params["mix_runs"] + params["baseline_detection_runs"] > 0
    folds = [Job(pipeline.fold_detector_job, s) for s in pipeline.fold_detector_specs(params, data)] if learns else []
    # the runs on detections take the score threshold chosen for the graph, which the main runs decide
    # (report.graph_thresholds): planned here at the detector's own, so their keys, and whether they are
    # done, are only known after the main runs; the short sweep and rescore jobs are not listed
    trained = pipeline.detection_runs(params, folder("rgb"), [j.folder(data / "jobs") for j in folds]) if learns else {}
    unique = {job.key(): job for job in [*detectors.values(), *folds, *main.values(), *trained.values(),
                                         *ablation.values(), *rgbd.values()]}
    return list(unique.values()), pipeline.job_work


def _jobs_09(params, data):
    from thesislib.binpicking import pipeline
    from thesislib.binpicking.picking.episodes import episode_jobs
    from thesislib.binpicking.picking.simulation import PickingConfig
    from thesislib.jobs import Job
    from thesislib.profiles import resolve_notebook

    upstream = resolve_notebook("03_relationship_models", params["profile"], seed=params["seed"],
                                device=params["device"])
    detector = Job(pipeline.detector_job, pipeline.detector_spec(upstream, 3, data))
    runs = pipeline.main_runs(upstream, detector.folder(data / "jobs"), runs=params["model_runs"])
    picking = PickingConfig(settle_steps=params["settle_steps"], max_picks=params["max_picks"])
    from thesislib.binpicking.relations.training import THRESHOLDS

    calibration = episode_jobs(upstream, detector, runs, params["calibration_scenes"], [], picking, params["device"],
                               data / "jobs", split="val", thresholds=THRESHOLDS)
    # the episodes' specs hold the matched thresholds, which the calibration decides: planned here without them,
    # so their keys (and whether they are done) are only known after the calibration jobs ran
    episodes = episode_jobs(upstream, detector, runs, params["n_scenes"], params["policies"].split(","), picking,
                            params["device"], data / "jobs")
    work = lambda spec: (len(spec["scenes"]) * len(spec.get("policies", ["calibration"])) if "scenes" in spec
                         else pipeline.job_work(spec))
    return [detector, *runs.values(), *calibration, *episodes], work


def _kind(spec) -> str:
    """Jobs of one kind cost alike per unit of work."""
    if "settings" in spec:  # notebook 03's relationship runs: the model and its ablation switches
        s = spec["settings"]
        return "/".join([s["kind"], s["edge_box"][:5], "emb" if s["embeddings"] else "-", "mp" if s["message_passing"]
                         else "-", s["pairs"][:5]])
    if "channels" in spec:
        return "detector"
    if "scenes" in spec:  # notebook 09's episodes
        return "episodes"
    if "view" in spec:  # notebook 07: a crop (or a sphere) of another size costs another amount per frame
        return f"{spec['view']}/{spec['crop_size']}"
    return spec.get("arm", spec.get("kind", "seed"))


def _seed(spec) -> int:
    return spec.get("seed", spec.get("settings", {}).get("seed", 0))


PLANNERS = {"03_relationship_models": _jobs_03, "09_picking_order": _jobs_09, "05_spherical_disks": _jobs_05, "06_vehicle_distances": _jobs_06, "07_spherical_distances": _jobs_07,
            "08_close_calls": _jobs_08}


def plan(notebook: str, data_dir: str | None = None) -> dict:
    from thesislib.jobs import DONE, complete
    from thesislib.profiles import chapter
    from thesislib.results import from_repo_root

    notebook = next((n for n in PLANNERS if n.startswith(notebook)), notebook) if notebook else notebook  # NB=09
    if notebook not in PLANNERS:
        raise SystemExit(f"NB must be one of {', '.join(PLANNERS)} (the notebooks whose runs are jobs); got {notebook!r}")
    scope = {"profile": "full", "seed": None, "results_dir": "results", "device": "auto"}  # seed: full's block
    params = chapter(notebook).resolve_scope(scope | ({"data_dir": data_dir} if data_dir else {}))
    data = from_repo_root(params["data_dir"])
    jobs, work = PLANNERS[notebook](params, data)
    kind = lambda spec: _kind(spec)
    rate = defaultdict(lambda: [0.0, 0.0])  # per kind: seconds and work of the jobs done on this machine
    names = {job.name for job in jobs}
    roots = {job.folder(data / "jobs").parent for job in jobs}
    for done in (path for root in roots for path in root.glob(f"*/{DONE}")):
        record = json.loads(done.read_text())
        if record["function"] in names and work(record["spec"]) > 0:
            rate[kind(record["spec"])][0] += record["seconds"]
            rate[kind(record["spec"])][1] += work(record["spec"])
    todo = [job for job in jobs if not complete(job.folder(data / "jobs"))]
    unmeasured = sorted({kind(job.spec) for job in todo if not rate[kind(job.spec)][1]})
    measured_todo = [job for job in todo if rate[kind(job.spec)][1]]
    left = sum(work(job.spec) * rate[kind(job.spec)][0] / rate[kind(job.spec)][1] for job in measured_todo)
    print(f"{notebook} at full: {len(jobs)} jobs of {', '.join(sorted(names))}, {len(jobs) - len(todo)} done")
    for job in jobs:
        state = "done" if complete(job.folder(data / "jobs")) else "to run"
        print(f"  {job.folder(data / 'jobs').name}  {kind(job.spec):<9} seed {_seed(job.spec):<7} "
              f"{work(job.spec):>9.0f} units  {state}")
    if measured_todo:
        measured = "; ".join(f"{k} {s / u * 1e3:.2f} ms per unit over {u:.0f}" for k, (s, u) in sorted(rate.items())
                             if u)
        print(f"{len(measured_todo)} of the {len(todo)} to run: about {left / 3600:.1f} CPU-hours on this machine's "
              f"kind, one thread per job (measured: {measured}; a unit costs what it cost in the jobs measured, "
              "whatever their sizes); on a cluster, divide by the jobs that run at once")
    if unmeasured:
        rest = sum(1 for job in todo if not rate[kind(job.spec)][1])
        print(f"the other {rest}, of the kind {', '.join(unmeasured)}: no job of that kind is done here yet, so no "
              "rate to estimate from (run the notebook at book, or at smoke, first)")
    return {"jobs": len(jobs), "todo": len(todo), "hours": None if unmeasured else left / 3600,
            "measured_hours": left / 3600, "unmeasured": unmeasured}


if __name__ == "__main__":
    plan(sys.argv[1] if len(sys.argv) > 1 else "", sys.argv[2] if len(sys.argv) > 2 else None)
