"""The typed views of the metrics of notebooks 02 (simulated bins), 03 (relationship models) and
09 (picking order): the :class:`thesislib.typed_results.Record` classes that their chapter objects'
schemas (``thesislib.binpicking.chapters``) parse the results files' JSON into, and that claims
read (``m.f1[family]["gn"].test_pred_boxes``). They are imported back into the chapters module."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..typed_results import Record, comparisons, field, mapping, number, numbers


def _optional(parse: Callable) -> Callable:
    return lambda value: None if value is None else parse(value)


@dataclass(frozen=True)
class SceneStatistics(Record):
    """Notebook 02's label statistics of one family (``metrics["statistics"][family]``)."""

    scenes: int
    objects_per_scene: dict
    edges_per_scene: dict
    class_imbalance: dict
    scenes_with_two_cycle: float
    scenes_with_longer_cycle: float
    edges_in_two_cycle: float
    edges_with_occluded_boundary: float
    edges_with_boundary_over_half_covered: float
    edges_thesis_occluded_pattern: float
    edges_small_overlap: float


@dataclass(frozen=True)
class RunScores(Record):
    """One model's runs on one family (``metrics["f1"][family][kind]``): per run, the final curve
    values, test F1 and thresholds with both kinds of box, test AP with ground-truth boxes, and test
    F1 with the fragments left out (``None`` where fragments are not known)."""

    train: list = field(numbers)
    val_pred_boxes: list = field(numbers)
    val_gt_boxes: list = field(numbers)
    test_pred_boxes: list = field(numbers)
    test_gt_boxes: list = field(numbers)
    threshold_pred_boxes: list = field(numbers)
    threshold_gt_boxes: list = field(numbers)
    test_ap_gt_boxes: list = field(numbers)
    test_pred_boxes_no_fragments: list | None = field(_optional(numbers))


@dataclass(frozen=True)
class PredictorScores(Record):
    """A trivial or perfect predictor's typed counts and scores (``metrics["trivial"][family][boxes][name]``)."""

    tp: int
    fp: dict
    fn: dict
    tn: dict
    images: int
    precision: float = field(number)
    recall: float = field(number)
    f1: float = field(number)


@dataclass(frozen=True)
class ArmScores(Record):
    """One arm's runs (model and training boxes): validation and test F1 with the detector's boxes,
    test F1 with ground-truth boxes, the per-scene test counts ``(runs, scenes, 3)``."""

    val_pred_boxes: list = field(numbers)
    test_pred_boxes: list = field(numbers)
    test_gt_boxes: list = field(numbers)
    counts_pred: list


@dataclass(frozen=True)
class DetectionTrained(Record):
    """A family's arms (``metrics["detection_trained"][family]``) and each detection-trained arm
    against its model's ground-truth-trained one."""

    arms: dict = field(mapping(ArmScores.from_dict))
    comparisons: dict = field(comparisons)


@dataclass(frozen=True)
class EndToEnd(Record):
    """A family's end-to-end headline (``metrics["end_to_end"][family]``, issue 31's keys)."""

    best_arm: str
    pred_box_f1: float = field(number)
    pred_box_f1_runs: list = field(numbers)
    gt_box_f1: float = field(number)
    ceiling: float = field(number)
    obstructed_recall: float = field(number)
    ap50: float = field(number)
    share_of_gt_box_f1: float | None = field(number)
    share_of_ceiling: float | None = field(number)


@dataclass(frozen=True)
class ThresholdScores(Record):
    """The detector's boxes kept from one score threshold (``metrics["graph_threshold"][family][rule]``):
    the ground-truth-trained GN runs' mean end-to-end F1 on validation and test (and per run), the
    detector's box F1 on validation and test, the test scenes' obstructed recall and kept boxes per image."""

    threshold: float = field(number)
    val_end_to_end_f1: float = field(number)
    end_to_end_f1: float = field(number)
    end_to_end_f1_runs: list = field(numbers)
    val_box_f1: float | None = field(number)
    box_f1: float | None = field(number)
    obstructed_recall: float | None = field(number)
    kept_per_image: float = field(number)


@dataclass(frozen=True)
class GraphThreshold(Record):
    """A family's detector score threshold for the relationship modules (``metrics["graph_threshold"][family]``):
    the ``rule`` asked (``end_to_end`` or ``box_f1``), the one ``chosen`` (or ``given``) and its
    ``threshold``, each rule's :class:`ThresholdScores` of the GN (``arm``; ``given``: ``None`` unless
    a score threshold was given), the ``grid``, the ground-truth-trained models the choice averaged
    (``chosen_from``) and their validation F1 at each threshold of the grid (``val_f1_by_threshold``:
    the mean of the models' means, what the choice read; ``val_f1_by_threshold_runs``: per model, each
    run's), the number of ``runs`` per model."""

    rule: str
    chosen: str
    threshold: float = field(number)
    box_f1: ThresholdScores = field(ThresholdScores.from_dict)
    end_to_end: ThresholdScores = field(ThresholdScores.from_dict)
    given: ThresholdScores | None = field(_optional(ThresholdScores.from_dict))
    grid: list = field(numbers)
    val_f1_by_threshold: list = field(numbers)
    val_f1_by_threshold_runs: dict
    runs: int
    arm: str
    chosen_from: list


@dataclass(frozen=True)
class StepScore(Record):
    f1: float = field(number)
    f1_runs: list = field(numbers)


@dataclass(frozen=True)
class TransferShare(Record):
    """What a module that transferred perfectly to the detector's boxes would keep
    (``report.transfer_share``): its precision and recall with ground-truth boxes, the share of true
    edges whose objects are both found, the F1 after the misses and its share of the ceiling."""

    precision: float = field(number)
    recall: float = field(number)
    found_share: float = field(number)
    f1: float = field(number)
    share_of_ceiling: float = field(number)


@dataclass(frozen=True)
class GapSteps(Record):
    """One arm of a family from ground-truth to detector boxes (``metrics["gap_steps"][family][arm]``):
    each step's F1, each step against the one before, and the formula's perfect transfer."""

    steps: dict = field(mapping(StepScore.from_dict))
    comparisons: dict = field(comparisons)
    transfer: TransferShare = field(TransferShare.from_dict)


@dataclass(frozen=True)
class PolicyScores(Record):
    """One picking policy's episodes (``metrics["policies"][policy]``): means, and the intervals of
    four of them."""

    success: float = field(number)
    removed: float = field(number)
    unnecessary: float = field(number)
    disturbance_m: float = field(number)
    failed_picks: float = field(number)
    episodes: int
    runs: int
    success_interval: dict
    removed_interval: dict
    unnecessary_interval: dict
    disturbance_m_interval: dict
    target_missed: float = field(number)
    stopped_at_max_picks: int
