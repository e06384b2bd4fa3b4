"""The detector of notebook 03, trained once and kept.

Training the detector is the longest single step of Chapter 3 on a CPU, and every relationship
run, the ablation and any later notebook (the picking notebook) uses the same one. So it is kept
under ``data/binpicking/detectors/<key>/``: ``detector.pt`` (the state dict, loaded with
``weights_only=True``) and ``info.json`` (its settings, the training time, the AP-against-time
curve measured during training, and the checkpoint's size and sha256). ``key`` hashes what
defines the trained weights: the training images, boxes and ignored marks (their bytes), the
:class:`DetectorSettings`, the source of the detector code (:mod:`thesislib.codehash`) and the
torch version. Both files are written atomically, ``info.json`` last, so a folder without it is
incomplete; a checkpoint whose size or checksum disagrees with ``info.json`` is trained again.
A process that finds another one training the same detector (``make test`` runs notebooks 03 and 09
side by side) waits for it on the folder's lock, then reads what it wrote. A detector trains on one
thread (:func:`thesislib.parallel.single_thread`), so that notebook 03 can train the RGB and the
RGB-D detector side by side with the same numbers as one after the other; a lone detector may
take ``threads`` = 2 (notebook 03's ``detector_threads``), which is part of its key, since its
numbers differ from a one-thread run's. Inside a job (:mod:`thesislib.jobs`) its training state is
kept every few minutes (:class:`thesislib.training.Resume`), so that a requeued job continues.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
import torchvision

from ...arguments import integer
from ...codehash import source_digest
from ...parallel import threads
from ...shards import locked
from ...training import resume_for
from ..checkpoints import load_checkpoint, save_checkpoint
from .detector import PRECISIONS, make_detector, train_detector


@dataclass(frozen=True)
class DetectorSettings:
    """Everything that shapes the trained detector besides its data."""

    image_size: int
    iterations: int
    in_channels: int = 3  # 3: RGB; 4: RGB-D
    width: int = 32  # the backbone's width (its last 3x3 convolution has 4 * width channels)
    batch: int = 4
    lr: float | None = None  # None: 0.02 per 16 images (the linear scaling rule)
    warm_up: float = 0.05
    anchor_sizes: tuple[int, ...] | None = None  # None: make_detector's default
    seed: int = 0
    precision: str = "fp32"  # "bf16": mixed-precision forward passes (train_detector)
    threads: int = 1  # torch's threads while it trains: a fixed number, so its numbers do not depend on the machine

    def __post_init__(self):
        for name in ("image_size", "iterations", "batch", "width", "threads"):
            value = getattr(self, name)
            integer(name, value, low=1)
        if self.in_channels not in (3, 4):
            raise ValueError(f"in_channels must be 3 (RGB) or 4 (RGB-D), got {self.in_channels!r}")
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}; got {self.precision!r}")

    def make(self):
        return make_detector(self.image_size, width=self.width, in_channels=self.in_channels,
                             anchor_sizes=self.anchor_sizes)


def detector_key(images, boxes: Sequence[np.ndarray], ignore: Sequence[np.ndarray] | None,
                 settings: DetectorSettings, device: str | torch.device = "cpu") -> str:
    """12 hex digits of the sha256 of the training data's bytes (``images``: a tensor, or any
    sequence of ``(C, S, S)`` tensors), the settings, the detector's code, the torch and
    torchvision versions and the kind of device it trains on (a GPU's arithmetic differs from the
    CPU's, so a CPU run never reads a GPU-trained detector)."""
    digest = hashlib.sha256()
    digest.update(json.dumps({"settings": asdict(settings), "torch": torch.__version__,
                              "torchvision": torchvision.__version__, "device": torch.device(device).type,
                              "images": len(images),
                              "shape": list(images[0].shape), "dtype": str(images[0].dtype)}, sort_keys=True).encode())
    digest.update(source_digest(__name__).encode())
    for k in range(len(images)):
        digest.update(images[k].contiguous().numpy().tobytes())
    for k, b in enumerate(boxes):
        digest.update(np.ascontiguousarray(b, np.float32).tobytes() + b"|")
        if ignore is not None:
            digest.update(np.ascontiguousarray(ignore[k], bool).tobytes() + b"|")
    return digest.hexdigest()[:12]


def load_cached(folder: Path, settings: DetectorSettings):
    """``(model, info)`` from a complete, intact cache folder, else ``None`` (with the reason)."""
    return load_checkpoint(folder, "detector", settings.make())


def cached_detector(root, images: torch.Tensor, boxes: Sequence[np.ndarray], settings: DetectorSettings,
                    ignore: Sequence[np.ndarray] | None = None, device: str | torch.device = "cpu",
                    checkpoints: Sequence[int] = (), evaluate: Callable | None = None,
                    progress: bool = False) -> tuple[torch.nn.Module, dict]:
    """The detector trained with ``settings`` on ``images`` ``(N, C, S, S)`` (uint8 or float in
    [0, 1]; a tensor or any sequence of images, such as a ``ConcatDataset`` of views) and their ``boxes`` (and ``ignore`` marks), from ``root/detectors/<key>/`` when it
    is there and intact, else trained (on ``device``) and stored. ``evaluate(model)`` (for
    example the AP on held-out training scenes) is called at each of ``checkpoints`` during
    training, and its results kept in ``info["curve"]`` with the training seconds so far.

    Returns the model on ``device`` and ``info``, whose ``"cached"`` says whether it was read."""
    key = detector_key(images, boxes, ignore, settings, device)
    folder = Path(root) / "detectors" / key
    with locked(folder):  # a process training the same detector finishes first; this one then reads it
        model, info = load_cached(folder, settings)
        if model is not None:
            return model.to(device), {**info, "cached": True, "key": key}
        if info != "not trained yet":
            print(info)
        torch.manual_seed(settings.seed)
        model = settings.make()
        curve, marks = [], set(checkpoints if evaluate is not None else ())
        resume = resume_for(f"detector-{key}")  # inside a job: a requeued job continues its training
        if resume is not None:
            resume.keep(curve=curve)

        def check(t, seconds):
            curve.append({"iteration": t, "seconds": round(seconds, 2), **(evaluate(model) if t in marks else {})})

        # the same numbers whether or not another run trains beside it (thesislib.parallel)
        with threads(settings.threads):
            losses = train_detector(model, images, boxes, settings.iterations, batch=settings.batch, lr=settings.lr,
                                    seed=settings.seed, ignore=ignore, warm_up=settings.warm_up, device=device,
                                    checkpoints=sorted(marks | {settings.iterations}), on_checkpoint=check,
                                    progress=progress, precision=settings.precision, resume=resume)
        info = save_checkpoint(folder, "detector", model, {
            "settings": asdict(settings), "seconds": round(curve[-1]["seconds"], 1),
            "curve": [c for c in curve if len(c) > 2], "loss_first_last": [float(np.mean(losses[:10])), float(np.mean(losses[-10:]))],
            "device": str(torch.device(device))})
        return model, {**info, "cached": False, "key": key}
