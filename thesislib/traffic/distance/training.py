"""Training a distance module as the thesis does: box noise ``k_noise`` drawn afresh for every batch,
a cosine learning rate with warm restarts, and the box layers trained first without pixels (with
larger batches): :func:`train_with_pixels` starts from a trained no-pixel module and keeps its box
layers frozen; :func:`train_control` gives the no-pixel module the same second stage without
pixels. Inside a job, the training state is kept every few minutes (:mod:`thesislib.training`)."""

from __future__ import annotations

import copy
import hashlib
import json
import math
import time
from dataclasses import asdict

import numpy as np
import torch

from ...training import random_state, resume_for, set_random_state
from ..dataset import VehiclePairs
from .batches import _device, _errors, _on, frame_batch
from .config import TrainConfig
from .evaluation import evaluate
from .module import DistanceModule

RESUME_EVERY_S = 300.0  # how often a job's training state is kept (thesislib.training.Resume)


def train(model: DistanceModule, train_data: VehiclePairs, val_data: VehiclePairs, config: TrainConfig,
          seed: int = 0, progress=None) -> dict:
    """Train ``model`` in place; keep the weights of the epoch with the lowest validation distance
    error. Returns the history: per epoch the learning rate at its start and the training
    (running, with fresh noise) and validation (fixed noise) errors of A, B and the distance;
    ``best_epoch`` (1-based), ``best_val_mae_m``, ``total_epochs`` (the most it may run),
    ``epochs_run`` (fewer when ``config.patience`` stopped it early), ``seconds``, ``config``."""
    if not isinstance(config, TrainConfig):
        raise ValueError(f"config must be a TrainConfig, got {type(config).__name__}")
    torch.manual_seed(seed)
    rng = np.random.default_rng([seed, 1])
    # inside a job (thesislib.jobs), the state after each epoch is kept every few minutes, so that a
    # requeued job continues at its next epoch with the numbers of an uninterrupted run
    tag = hashlib.sha256(json.dumps([asdict(config), seed, model.use_pixels], sort_keys=True).encode()).hexdigest()[:8]
    resume = resume_for(f"distance-{tag}", RESUME_EVERY_S)
    if config.freeze_boxes:
        for p in model.d_bbox.parameters():
            p.requires_grad_(False)
    params = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.AdamW(params, lr=config.lr, weight_decay=config.weight_decay)
    n_batches = max(1, -(-train_data.n_frames // config.frames_per_batch))
    schedule = torch.optim.lr_scheduler.CosineAnnealingWarmRestarts(optimiser, T_0=config.restart_epochs * n_batches)
    keys = ("err_a", "err_b", "err_d")
    history = {"lr": [], "train": {k: [] for k in keys}, "val": {k: [] for k in keys}}
    best, best_state, start, first, before = math.inf, None, time.perf_counter(), 0, 0.0
    state = resume.load(_device(model)) if resume is not None else None
    if state is not None:
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        set_random_state(state["rng"])
        rng.bit_generator.state = state["numpy_rng"]
        history, best, best_state, first, before = (state["history"], state["best"], state["best_state"],
                                                    state["epoch"] + 1, state["seconds"])
    for epoch in range(first, config.epochs):
        model.train()
        history["lr"].append(optimiser.param_groups[0]["lr"])
        sums, count = np.zeros(3), 0
        order = rng.permutation(train_data.n_frames)
        for b in range(n_batches):
            frames = order[b * config.frames_per_batch:(b + 1) * config.frames_per_batch]
            images, index, boxes, pairs, targets = _on(_device(model), *frame_batch(
                train_data, frames, config.k_noise, rng, config.box_kind, config.target, config.same_offset, swap=True,
                images=model.image_batch))
            if len(pairs):
                errors = _errors(model(images, index, boxes, pairs, **model.frame_inputs(train_data, frames)), targets)
                loss = sum(e.mean() for e in errors)
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                sums += [e.detach().sum().item() for e in errors]
                count += len(pairs)
            schedule.step()
        for k, s in zip(keys, sums / max(count, 1)):
            history["train"][k].append(float(s))
        val = evaluate(model, val_data, config.k_noise, config.eval_seed, config.box_kind, config.target,
                       config.same_offset)
        for k in keys:
            history["val"][k].append(val[f"mae_{k[-1]}"])
        if val["mae_d"] < best:
            best, best_state = val["mae_d"], copy.deepcopy(model.state_dict())
            history["best_epoch"] = epoch + 1
        if config.patience and epoch + 1 - history["best_epoch"] >= config.patience:  # early stopping
            if progress is not None:
                progress.update(1)
            break
        if progress is not None:
            progress.update(1)
        if resume is not None and epoch < config.epochs - 1 and resume.due():
            resume.save({"epoch": epoch, "model": model.state_dict(), "optimiser": optimiser.state_dict(),
                         "schedule": schedule.state_dict(), "rng": random_state(), "numpy_rng": rng.bit_generator.state,
                         "history": history, "best": best, "best_state": best_state,
                         "seconds": before + time.perf_counter() - start}, _device(model))
    model.load_state_dict(best_state)
    for p in model.parameters():
        p.requires_grad_(True)
    history.update(best_val_mae_m=float(best), total_epochs=config.epochs, epochs_run=len(history["lr"]),
                   seconds=before + time.perf_counter() - start, config=asdict(config))
    return history


def train_no_pixel(train_data, val_data, config: TrainConfig, seed: int = 0, progress=None, device: str = "cpu",
                   **module_kwargs):
    """A fresh D_d^no-pixel, trained on ``device``: ``(model, history)``."""
    torch.manual_seed(seed)
    model = DistanceModule(use_pixels=False, image_size=train_data.image_size, **module_kwargs)
    model.fit_targets(train_data)
    model.to(device)
    return model, train(model, train_data, val_data, config, seed, progress)


def train_with_pixels(train_data, val_data, config: TrainConfig, boxes_from: DistanceModule, seed: int = 0,
                      progress=None):
    """D_d started from the trained no-pixel module ``boxes_from`` (its box layers, head and target
    scale; the pixel branch is fresh), trained with pixels: ``(model, history)``. With
    ``config.freeze_boxes`` the box layers stay as ``boxes_from`` trained them, as in the thesis."""
    if not isinstance(boxes_from, DistanceModule) or boxes_from.use_pixels:
        raise ValueError("boxes_from must be a trained no-pixel DistanceModule")
    torch.manual_seed(seed)
    model = DistanceModule(use_pixels=True, image_size=tuple(int(x) for x in boxes_from.box_scale[:2]),
                           crop_size=boxes_from.crop_size, width=boxes_from.width)
    fresh = {k: v for k, v in model.state_dict().items() if k.startswith("d_pixels.")}
    model.to(_device(boxes_from))  # on the device of the run it starts from
    model.load_state_dict({**boxes_from.state_dict(), **fresh})
    return model, train(model, train_data, val_data, config, seed, progress)


def train_control(train_data, val_data, config: TrainConfig, boxes_from: DistanceModule, seed: int = 0,
                  progress=None):
    """The control arm of :func:`train_with_pixels`: a copy of the trained no-pixel module
    ``boxes_from`` given the same second stage (``config``: its epochs, batches, learning rate and
    frozen box layers) without pixels, so that only its head trains on. D_d against this arm
    measures what the pixels add, not what more training adds: ``(model, history)``."""
    if not isinstance(boxes_from, DistanceModule) or boxes_from.use_pixels:
        raise ValueError("boxes_from must be a trained no-pixel DistanceModule")
    torch.manual_seed(seed)
    model = copy.deepcopy(boxes_from)
    return model, train(model, train_data, val_data, config, seed, progress)
