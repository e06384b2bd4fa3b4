"""What notebook 05 reports from its runs: the runs of a setting read back as histories, the error
curves and the errors at the budget and after 10 s, the c chosen on validation, and the spherical
against the planar network through :mod:`thesislib.stats`. The notebook holds the narrative, the
calls, the tables and the plots.

``histories[kind][c]`` is the list of one model's and c's runs (:func:`~.rpn.history_of`), ``c``
a string (a JSON key)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..stats import compare, compare_percentile, family_confidence
from ..style import markdown_table
from .rpn import KINDS, errors_at, history_of, p20_at, p20_curve, planned_runs


def train_all(params: dict, channels: Sequence[int], folder, executor, device, **cap_settings) -> dict:
    """Every (model, c, run) of one setting as jobs (:func:`~.rpn.planned_runs`, in interleaved
    order), run on ``executor`` with their folders under ``folder`` (a finished run is read back):
    ``{kind: {c: [history, ...]}}``, run r (seed ``seed + 1000 r``) at index r."""
    from .. import jobs

    planned = planned_runs(params, channels, **cap_settings)
    out = {kind: {str(c): [None] * params["runs"] for c in channels} for kind in KINDS}
    for job, result in zip(planned, jobs.run(planned, folder, executor, device)):
        out[job.spec["kind"]][str(job.spec["c"])][(job.spec["seed"] - params["seed"]) // 1000] = history_of(result)
    return out


def errors_of_runs(histories: list[dict], **when) -> np.ndarray | None:
    """Per-cap test errors of every run at a time (``seconds``) or an ``epoch``, ``(runs, caps)``;
    ``None`` if a run stopped before."""
    rows = [errors_at(h, **when) for h in histories]
    return None if any(r is None for r in rows) else np.stack(rows)


def curve_metrics(histories: dict, budget_s: float) -> dict:
    """The fields of notebook 05's metrics read off the histories: the 20th-percentile test error
    along training, at the budget and after 10 s, the mean validation error at the budget (which
    chooses c), the epochs each run trained and those it finished within the budget."""
    by = lambda f: {kind: {c: f(h) for c, h in by_c.items()} for kind, by_c in histories.items()}
    return {"p20_error_curves": by(lambda h: p20_curve(h, "test")),
            "p20_error_at_budget": by(lambda h: p20_at(h, budget_s, "test")),
            "p20_error_at_10s": by(lambda h: p20_at(h, 10.0, "test")),
            "val_mean_error_at_budget": by(lambda h: float(np.mean([errors_at(x, seconds=budget_s, split="val").mean()
                                                                   for x in h]))),
            "epochs": by(lambda h: [x["epochs"] for x in h]),
            "epochs_within_budget": by(lambda h: [max(e for t, e in zip(x["time_s"], x["epoch"]) if t <= budget_s)
                                                  for x in h])}


def best_c(val_at_budget: dict, kind: str) -> str:
    """The c of ``kind`` with the lowest mean validation error at the budget (never a test score)."""
    return min(val_at_budget[kind], key=lambda c: val_at_budget[kind][c])


def spherical_comparisons(histories: dict, channels: Sequence[int], val_at_budget: dict, budget_s: float,
                          epochs: int, effects: dict) -> tuple[dict, dict, dict, float]:
    """Spherical against planar (per-cap test errors, lower is better, runs paired by seed and caps
    paired): the c chosen on validation of each at the budget (the claim's primary, 95 %) and after
    ``epochs`` epochs, and each c at both points; those 2 × len(channels) + 1 are one Bonferroni
    family. Beside them, Figure 4.8 as the thesis reads it (``p20_at_budget``): each model's c with
    the lowest 20th-percentile validation error at the budget, compared by their 20th percentiles
    over runs on the test caps (:func:`~thesislib.stats.compare_percentile`: exploratory at a few
    runs, outside the family). Returns the chosen c's, the headline comparisons and the by-c ones
    (by point, then c) as :class:`~thesislib.stats.Comparison` objects, and the family's confidence;
    the chosen c's hold ``<kind>_p20`` too, the c's of Figure 4.8's reading."""
    when = {"at_budget": {"seconds": budget_s}, "at_epochs": {"epoch": epochs}}
    family = family_confidence(2 * len(channels) + 1)
    runs_of = lambda kind, c, w: errors_of_runs(histories[kind][c], **w)
    pair = lambda s, p, w, level: compare(runs_of("spherical", s, w), runs_of("planar", p, w),
                                          lower_is_better=True, confidence=level, **effects)
    by_c = {point: {str(c): pair(str(c), str(c), w, family) for c in channels} for point, w in when.items()}
    chosen = {kind: best_c(val_at_budget, kind) for kind in KINDS}
    headline = {point: pair(chosen["spherical"], chosen["planar"], w, 0.95 if point == "at_budget" else family)
                for point, w in when.items()}
    val_p20 = {kind: {c: p20_at(h, budget_s, "val") for c, h in histories[kind].items()} for kind in KINDS}
    for kind in KINDS:  # the c of the lowest validation 20th percentile (a run stopped early: never chosen)
        chosen[f"{kind}_p20"] = min(val_p20[kind], key=lambda c: (val_p20[kind][c] is None, val_p20[kind][c] or 0.0))
    at = when["at_budget"]
    headline["p20_at_budget"] = compare_percentile(runs_of("spherical", chosen["spherical_p20"], at),
                                                   runs_of("planar", chosen["planar_p20"], at), 20,
                                                   lower_is_better=True, **effects)
    return chosen, headline, by_c, family


def extra_metrics(result: dict, c: str, budget_s: float) -> dict:
    """One setting beyond the thesis at one c: each model's 20th-percentile test error at the
    budget, spherical against planar there (95 %, no claim's δ) and the error curves."""
    h = {kind: result[kind][c] for kind in KINDS}
    return {"p20_error_at_budget": {kind: p20_at(h[kind], budget_s, "test") for kind in KINDS},
            "spherical_vs_planar_at_budget": compare(errors_of_runs(h["spherical"], seconds=budget_s),
                                                     errors_of_runs(h["planar"], seconds=budget_s),
                                                     lower_is_better=True).as_dict(),
            "p20_error_curve": {kind: p20_curve(h[kind], "test") for kind in KINDS}}


def format_error(value: float | None) -> str:
    """A 20th-percentile error for a table: one decimal and a percent sign (``"7.3 %"``), ``"—"``
    when undefined (``None``: a run stopped before)."""
    return "—" if value is None else f"{value:.1f} %"


def error_table(metrics: dict, channels: Sequence[int], budget_s: float) -> str:
    """The Markdown table of each c's 20th-percentile test errors (of :func:`curve_metrics`, in
    ``metrics``): planar and spherical after 10 s (unless the budget is 10 s), at the budget, and the
    median epochs within the budget of each, a row per c of ``channels``."""
    at_10 = budget_s != 10.0  # the thesis's 10 s, when it is not the budget itself
    errors = [metrics["p20_error_at_10s"]] * at_10 + [metrics["p20_error_at_budget"]]
    epochs = metrics["epochs_within_budget"]
    rows = [[c] + [format_error(e[kind][str(c)]) for e in errors for kind in ("planar", "spherical")]
            + [f"{np.median(epochs['planar'][str(c)]):.0f} / {np.median(epochs['spherical'][str(c)]):.0f}"]
            for c in channels]
    header = ["c"] + (["planar, 10 s", "spherical, 10 s"] if at_10 else []) + [
        f"planar, {budget_s:g} s", f"spherical, {budget_s:g} s", "epochs within the budget (planar / spherical)"]
    return markdown_table(header, rows)
