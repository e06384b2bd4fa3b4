"""How one distance module is trained: the validated settings (:class:`TrainConfig`), the kinds of
box and of target a batch takes, and the thesis's two-stage schedule."""

from __future__ import annotations

from dataclasses import dataclass

from ...arguments import integer, number

BOX_KINDS = ("corners", "mask")
TARGETS = ("centroid", "closest")


@dataclass(frozen=True)
class TrainConfig:
    """How one module is trained; invalid values raise ``ValueError`` naming the field."""

    epochs: int = 30
    frames_per_batch: int = 4
    lr: float = 1e-3
    weight_decay: float = 1e-4
    k_noise: float = 0.2
    restart_epochs: int = 10  # period of the cosine schedule's warm restarts
    box_kind: str = "corners"
    target: str = "centroid"
    same_offset: bool = False
    freeze_boxes: bool = False
    eval_seed: int = 0  # seeds the validation noise, the same every epoch (notebook 06: its own seed)
    patience: int = 0  # stop once this many epochs in a row have not lowered the validation error (0: never)

    def __post_init__(self):
        for name, low in (("epochs", 1), ("frames_per_batch", 1), ("restart_epochs", 1), ("eval_seed", 0),
                          ("patience", 0)):
            value = getattr(self, name)
            integer(name, value, low=low)
        for name in ("lr", "weight_decay", "k_noise"):
            value = getattr(self, name)
            number(name, value, low=0)
        if self.lr == 0:
            raise ValueError("lr must be positive, got 0")
        if self.box_kind not in BOX_KINDS:
            raise ValueError(f"box_kind must be one of {', '.join(BOX_KINDS)}; got {self.box_kind!r}")
        if self.target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {self.target!r}")


def thesis_schedule(epochs_no_pixel: int, epochs_pixels: int, cosine_periods: int, k_noise: float,
                    same_offset: bool, eval_seed: int) -> tuple[TrainConfig, TrainConfig]:
    """The two stages of the thesis's schedule: D_d^no-pixel (batches of 8 frames, learning rate
    3e-3) and the second stage of D_d and of its control arm (batches of 4 frames, 1e-3, box
    layers frozen), each with ``cosine_periods`` warm restarts. ``eval_seed`` (the notebook's seed)
    draws the validation noise, the same for every run and epoch of one notebook run."""
    common = dict(k_noise=k_noise, same_offset=same_offset, eval_seed=eval_seed)
    first = TrainConfig(epochs=epochs_no_pixel, frames_per_batch=8, lr=3e-3,
                        restart_epochs=max(1, epochs_no_pixel // cosine_periods), **common)
    second = TrainConfig(epochs=epochs_pixels, frames_per_batch=4, lr=1e-3,
                         restart_epochs=max(1, epochs_pixels // cosine_periods), freeze_boxes=True, **common)
    return first, second
