"""Notebook 06's training runs as jobs of :mod:`thesislib.jobs`: one run of an arm
(:func:`distance_run`), the notebook's runs in their two stages (:func:`planned_runs`), and their
work for ``make plan-full``'s estimates."""

from __future__ import annotations

from dataclasses import asdict

from ..dataset import VehiclePairs
from .config import TrainConfig, thesis_schedule
from .module import module_from_state
from .training import train_control, train_no_pixel, train_with_pixels


RUN_ARMS = ("no_pixel", "pixels", "control")


def distance_run(spec: dict) -> dict:
    """One training run of notebook 06, as a job of :mod:`thesislib.jobs`: ``spec["arm"]`` one of
    :data:`RUN_ARMS` (``no_pixel`` by :func:`train_no_pixel`; ``pixels`` and ``control`` by
    :func:`train_with_pixels` and :func:`train_control`, started from the no-pixel run whose job
    folder is ``spec["start_from"]``), on the data sets ``spec["train"]`` and ``spec["validation"]``
    (``[folder, n_frames]`` of :func:`~thesislib.traffic.sim.frames.generate_dataset`, relative to the
    repository root or absolute), with the :class:`TrainConfig` fields ``spec["config"]``,
    ``spec["seed"]``, ``spec["crop_size"]`` and ``spec["device"]`` (chosen where the job runs).
    Returns the module's ``state`` and its training ``history``."""
    from ...jobs import read_output
    from ...reproducibility import choose_device
    from ...results import repo_root

    if spec["arm"] not in RUN_ARMS:
        raise ValueError(f"arm must be one of {', '.join(RUN_ARMS)}; got {spec['arm']!r}")
    train_data, val_data = (VehiclePairs(repo_root() / spec[k][0], spec[k][1]) for k in ("train", "validation"))
    config, device = TrainConfig(**spec["config"]), choose_device(spec["device"])
    if spec["arm"] == "no_pixel":
        model, history = train_no_pixel(train_data, val_data, config, seed=spec["seed"], device=device,
                                        crop_size=spec["crop_size"])
    else:
        start = read_output(repo_root() / spec["start_from"])["state"]
        boxes_from = module_from_state(start, False, train_data.image_size, spec["crop_size"], device)
        second = train_with_pixels if spec["arm"] == "pixels" else train_control
        model, history = second(train_data, val_data, config, boxes_from, seed=spec["seed"])
    return {"state": model.state_dict(), "history": history}


def planned_runs(params: dict, train: tuple, validation: tuple, root) -> tuple[list, list]:
    """Notebook 06's training runs as jobs of :mod:`thesislib.jobs`, from its resolved ``params``
    and its data sets ``(folder, n_frames)``: the first stage (the no-pixel runs, then the extra
    experiments' closest-distance and mask-box runs) and the second (D_d and its control arm, each
    run r started from no-pixel run r's folder under ``root``). The notebook submits them; ``make
    plan-full`` lists them."""
    from dataclasses import replace

    from ...jobs import Job, relative

    first, second = thesis_schedule(params["epochs_no_pixel"], params["epochs_pixels"], params["cosine_periods"],
                                    params["k_noise"], params["noise_draws"] == "shared", eval_seed=params["seed"])
    spec = lambda arm, config, seed, **more: {"arm": arm, "config": asdict(config), "seed": params["seed"] + seed,
                                             "train": [relative(train[0]), int(train[1])],
                                             "validation": [relative(validation[0]), int(validation[1])],
                                             "crop_size": params["crop_size"], "device": params["device"], **more}
    runs, extra = params["runs_no_pixel"], params["extra_runs"]
    stage_one = ([Job(distance_run, spec("no_pixel", first, r)) for r in range(runs)]
                 + [Job(distance_run, spec("no_pixel", replace(first, target="closest"), 100 + r)) for r in range(extra)]
                 + [Job(distance_run, spec("no_pixel", replace(first, box_kind="mask"), r)) for r in range(extra)])
    start = lambda r: {"start_from": relative(stage_one[r].folder(root))}
    stage_two = [Job(distance_run, spec(arm, second, r, **start(r))) for arm in ("pixels", "control")
                 for r in range(params["runs_pixels"])]
    return stage_one, stage_two


def run_work(spec: dict) -> float:
    """A :func:`distance_run`'s work in frame-epochs (its epochs times its training frames; the
    pixel arms see images and weigh more per frame-epoch), for ``make plan-full``'s estimates."""
    return float(spec["config"]["epochs"] * spec["train"][1])


def trained_runs(outputs: list[dict], image_size, crop_size: int, device: str,
                 with_pixels: bool = False) -> list[tuple]:
    """The ``(module, history)`` runs of finished :func:`distance_run` jobs (``outputs``: their
    ``{"state", "history"}``, in order): each module rebuilt from its weights by
    :func:`~.module.module_from_state`, with its pixel branch if ``with_pixels`` (the D_d arm), on
    ``device``; the lists an arm of :mod:`thesislib.traffic.distance.report` is made of."""
    return [(module_from_state(d["state"], with_pixels, image_size, crop_size, device), d["history"])
            for d in outputs]
