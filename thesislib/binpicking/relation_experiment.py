"""The pieces of notebook 03's experiment: models by name, the 2^3 ablation, training with curves,
and the data as tensors (so the notebook holds calls and plots only)."""

from __future__ import annotations

import itertools
from typing import Sequence

import numpy as np
import torch

from .relation_models import GraphNetwork, VmrnBaseline
from .relation_training import SceneRecord, evaluate, train_relations
from .sources import load_simulated, to_tensors

MODEL_KINDS = ("baseline", "gn")
CURVE_SETS = ("train", "val_pred_boxes", "val_gt_boxes")
# (edge box, box embeddings, message passing): the thesis's recommended ablation, Section 3.6
ABLATION = tuple(itertools.product(("intersection", "union"), (True, False), (True, False)))


def ablation_key(edge_box: str, embeddings: bool, message_passing: bool) -> str:
    """``"B∩m+emb+mp"``-style names: the edge box, then ``emb`` / ``no-emb``, ``mp`` / ``no-mp``."""
    return "+".join(("B∩m" if edge_box == "intersection" else "B∪", "emb" if embeddings else "no-emb",
                     "mp" if message_passing else "no-mp"))


def make_model(kind: str, width: int, margin: float, in_channels: int = 256, edge_box: str = "intersection",
               embeddings: bool = True, message_passing: bool = True):
    """``"baseline"`` (VMRN-like) or ``"gn"`` (the graph network, with the ablation's switches)."""
    if kind == "baseline":
        return VmrnBaseline(in_channels=in_channels, width=width)
    if kind == "gn":
        return GraphNetwork(in_channels=in_channels, width=width, margin=margin, edge_box=edge_box,
                            embeddings=embeddings, message_passing=message_passing)
    raise ValueError(f"kind must be one of {', '.join(MODEL_KINDS)}; got {kind!r}")


def load_scenes(root, family: str, n_scenes: int, image_size: int, seed: int, workers: int,
                physical: bool = False) -> tuple[torch.Tensor, list[dict]]:
    """The simulated data set of ``family`` (made if missing, else read from its cache) as
    :func:`~thesislib.binpicking.sources.to_tensors` gives it: images ``(N, 3, S, S)`` in [0, 1]
    and the labels of each scene (no masks)."""
    return to_tensors(load_simulated(root, family, n_scenes, image_size, seed, workers, physical), image_size)


def train_with_curves(model, train: Sequence[SceneRecord], val: Sequence[SceneRecord], image_size: int,
                      iterations: int, checkpoints: int, seed: int, imbalance: str, n_track: int | None = None,
                      progress: bool = True) -> dict:
    """Train ``model`` (ground-truth boxes) and record F1 at ``checkpoints`` evenly spaced iteration
    counts (and at 0) on the first ``n_track`` training scenes (default: as many as ``val``) with
    ground-truth boxes, and on ``val`` with the detector's and with ground-truth boxes."""
    torch.manual_seed(seed)
    track = list(train[: n_track or len(val)])
    sets = {"train": (track, "gt"), "val_pred_boxes": (val, "pred"), "val_gt_boxes": (val, "gt")}
    marks = sorted({0, *np.linspace(0, iterations, checkpoints + 1).round().astype(int).tolist()})
    history = train_relations(model, train, image_size, iterations, seed=seed, imbalance=imbalance,
                              checkpoints=marks, on_checkpoint=lambda m: evaluate(m, sets, image_size),
                              progress=progress)
    curves = {"iterations": history["checkpoints"],
              **{name: [e[name] for e in history["evaluations"]] for name in CURVE_SETS}}
    return {"curves": curves, "final": {name: curves[name][-1] for name in CURVE_SETS},
            "seconds": history["seconds"], "pos_weight": history["pos_weight"], "loss": history["loss"]}
