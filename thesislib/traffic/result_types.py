"""The typed views of notebook 08's metrics (close calls): the
:class:`thesislib.typed_results.Record` classes that its chapter object's schema
(``thesislib.traffic.chapters``) parses the results files' JSON into, and that claims read. They
are imported back into the chapters module."""

from __future__ import annotations

from dataclasses import dataclass

from ..typed_results import Record, field, number, numbers


@dataclass(frozen=True)
class EventScores(Record):
    """One estimator's close calls on the test sequences (``metrics["events"][estimator]``):
    precision, recall and count error per hour with their intervals (``Estimate`` dicts), the mean
    event F1, the TTC threshold chosen on validation, and the runs that predicted nothing."""

    precision: dict
    recall: dict
    count_error: dict
    f1: float = field(number)
    threshold_s: float = field(number)
    runs_without_predictions: int


@dataclass(frozen=True)
class OnsetScores(Record):
    """One predictor's onsets at one lead (``metrics["anticipation"][predictor][lead]``): AUC and
    AP, and their intervals."""

    auc: float | None = field(number)
    ap: float | None = field(number)
    auc_interval: list = field(numbers)
    ap_interval: list = field(numbers)
