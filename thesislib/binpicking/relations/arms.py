"""Notebook 03's arms, declared once: which relationship model learns from which boxes, with how
many seeds, and below how many seeds its comparison is exploratory.

An :class:`Arm` is a row of :data:`ARMS`; the pipeline plans each arm's runs from it
(:func:`thesislib.binpicking.pipeline.arm_runs`), the report scores and compares every arm it
finds (:mod:`thesislib.binpicking.report`), and the chapter's claims name arms by
:attr:`Arm.name` (``"gn/detections"``). Adding an arm is one row here and, if a claim reads it,
one claim in ``thesislib/binpicking/chapters.py`` (CONTRIBUTING: "Add an arm").

The models themselves: :func:`make_model` builds the VMRN-like baseline or the graph network by
its kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from .models import GraphNetwork, VmrnBaseline

MODEL_KINDS = ("baseline", "gn")
# what a relationship module learns from: the training scenes' ground-truth boxes (the thesis), the
# boxes a detector that never saw them finds there (cross-fitted), or both
TRAINING_BOXES = ("gt", "detections", "mix")


@dataclass(frozen=True)
class Arm:
    """One arm of notebook 03: the relationship ``model`` (:data:`MODEL_KINDS`), the boxes it is
    trained on (``training``: :data:`TRAINING_BOXES`), the parameter that counts its seeds
    (``runs``; run k has seed ``seed + k`` and is paired with run k of every other arm), whether its
    runs record learning curves (``curves``), and ``exploratory_below``: numbers, or names of
    parameters, whose largest value its seeds must reach for its comparison to get a verdict
    (below it, the comparison is exploratory)."""

    model: str
    training: str = "gt"
    runs: str = "runs"
    curves: bool = False
    exploratory_below: tuple[int | str, ...] = ()

    def __post_init__(self):
        if self.model not in MODEL_KINDS:
            raise ValueError(f"model must be one of {', '.join(MODEL_KINDS)}; got {self.model!r}")
        if self.training not in TRAINING_BOXES:
            raise ValueError(f"training must be one of {', '.join(TRAINING_BOXES)}; got {self.training!r}")

    @property
    def name(self) -> str:
        """``"<model>/<training boxes>"``, e.g. ``"gn/detections"``: the arm's key in the metrics."""
        return arm_name(self.model, self.training)

    @property
    def learns_from_detections(self) -> bool:
        """Whether its runs need the cross-fitting fold detectors."""
        return self.training != "gt"

    def seeds(self, params: Mapping) -> int:
        """How many seeds it runs with the resolved ``params``."""
        return int(params[self.runs])

    def exploratory(self, params: Mapping) -> bool:
        """Whether it has fewer seeds than its comparison needs for a verdict."""
        if not self.exploratory_below:
            return False
        needed = [params[x] if isinstance(x, str) else x for x in self.exploratory_below]
        return self.seeds(params) < max(needed)


ARMS: tuple[Arm, ...] = (
    Arm("baseline", curves=True),  # the thesis's two models, on ground-truth boxes
    Arm("gn", curves=True),
    Arm("baseline", "detections", runs="baseline_detection_runs", exploratory_below=(2,)),
    Arm("gn", "detections", runs="detection_runs", exploratory_below=(2,)),
    Arm("gn", "mix", runs="mix_runs", exploratory_below=(2,)),  # a primary of its own: its own seeds decide
)


def arm(name: str) -> Arm:
    """The arm of :data:`ARMS` named ``name``."""
    for a in ARMS:
        if a.name == name:
            return a
    raise ValueError(f"arm must be one of {', '.join(a.name for a in ARMS)}; got {name!r}")


def ground_truth_arms() -> tuple[Arm, ...]:
    """The arms trained on ground-truth boxes (notebook 03's main runs, which notebook 09 reads)."""
    return tuple(a for a in ARMS if not a.learns_from_detections)


def detection_arms() -> tuple[Arm, ...]:
    """The arms that learn from the cross-fitted detections."""
    return tuple(a for a in ARMS if a.learns_from_detections)


def arm_name(kind: str, training: str) -> str:
    """An arm's name: ``"<model>/<training boxes>"``, e.g. ``"gn/detections"``."""
    return f"{kind}/{training}"


def make_model(kind: str, width: int, margin: float, in_channels: int = 256, edge_box: str = "intersection",
               embeddings: bool = True, message_passing: bool = True, pairs: str | None = None):
    """``"baseline"`` (VMRN-like) or ``"gn"`` (the graph network, with the ablation's switches and
    its set of scored pairs, see :class:`~thesislib.binpicking.relations.models.GraphNetwork`)."""
    if kind == "baseline":
        return VmrnBaseline(in_channels=in_channels, width=width)
    if kind == "gn":
        return GraphNetwork(in_channels=in_channels, width=width, margin=margin, edge_box=edge_box,
                            embeddings=embeddings, message_passing=message_passing, pairs=pairs)
    raise ValueError(f"kind must be one of {', '.join(MODEL_KINDS)}; got {kind!r}")
