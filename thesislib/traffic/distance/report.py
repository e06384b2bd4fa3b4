"""What notebook 06 reports from its trained distance modules: each arm's test errors, the
thesis's comparison and its control through :mod:`thesislib.stats`, the box-noise sweep, and the
two experiments beyond the thesis (the closest distance as the target, tight boxes). The notebook
holds the narrative, the calls, the tables and the plots.

An arm is a list of ``(model, history)`` runs (``no_pixel``, ``pixels`` and ``control``); run r
of ``pixels`` and of ``control`` starts from no-pixel run r, so runs are paired by index."""

from __future__ import annotations

import numpy as np

from ...stats import compare, family_confidence
from .evaluation import evaluate, frame_errors

# (first arm, second arm, what the comparison asks), the primary first
ARM_PAIRS = {"pixels_vs_control": ("pixels", "control", "D_d against its control arm (what the pixels add)"),
             "pixels_vs_no_pixel": ("pixels", "no_pixel",
                                    "D_d against the no-pixel run it started from (the thesis's comparison)"),
             "control_vs_no_pixel": ("control", "no_pixel",
                                     "the control against its no-pixel run (what more training adds)")}
# each a claim's primary comparison (chapters: pixels_help_distance, the thesis's contrast with its Δ;
# pixels_beyond_training, the pixels' share with training held equal, δ only), each at 95 %
PRIMARIES = ("pixels_vs_no_pixel", "pixels_vs_control")
PRIMARY = PRIMARIES[0]  # the thesis's own comparison (Table 4.2)


def level_key(k: float) -> str:
    """A noise level as a results file's key (``"0.20"``)."""
    return f"{k:.2f}"


def test_scores(arms: dict, data, k_noise: float, seed: int, same_offset: bool) -> dict:
    """Every run of every arm on the test pairs: ``tested`` (:func:`~.evaluation.evaluate` per run),
    ``per_frame`` (``(runs, frames)`` mean errors per arm), ``frame_pairs`` (pairs per frame, the
    weights), and the fields ``test_mae_m``, ``best_val_mae_m``, ``runs`` and ``test_per_frame`` of
    the notebook's metrics."""
    tested = {arm: [evaluate(m, data, k_noise, seed=seed, same_offset=same_offset) for m, _ in runs]
              for arm, runs in arms.items()}
    per_frame = {arm: np.array([frame_errors(r, data.n_frames)[0] for r in results]) for arm, results in tested.items()}
    frame_pairs = frame_errors(tested["pixels"][0], data.n_frames)[1]
    return {"tested": tested, "per_frame": per_frame, "frame_pairs": frame_pairs,
            "test_mae_m": {arm: [r["mae_d"] for r in results] for arm, results in tested.items()},
            "best_val_mae_m": {arm: [h["best_val_mae_m"] for _, h in runs] for arm, runs in arms.items()},
            "runs": {arm: [{"best_epoch": h["best_epoch"], "total_epochs": h["total_epochs"], "seconds": h["seconds"]}
                           for _, h in runs] for arm, runs in arms.items()},
            "test_per_frame": {"pairs": frame_pairs.tolist(), **{arm: v.tolist() for arm, v in per_frame.items()}}}


def arm_comparisons(per_frame: dict, frame_pairs, runs: int, distance_effects: dict) -> dict:
    """The arms of :data:`ARM_PAIRS` against each other on the per-frame test errors (lower is
    better, runs paired, frames weighted by their pairs), the first ``runs`` runs of each: the
    two primaries of :data:`PRIMARIES` at 95 % each (each claim is tested on its own), the other a
    family of its own; the thesis's Δ only where the thesis compares the same arms, D_d against
    D_d^no-pixel (``distance_effects``: the claim's δ and Δ); the others are judged with δ alone."""
    delta_only = {"smallest_effect": distance_effects["smallest_effect"]}
    effects = {key: distance_effects if key == "pixels_vs_no_pixel" else delta_only for key in ARM_PAIRS}
    others = len(ARM_PAIRS) - len(PRIMARIES)
    return {key: compare(per_frame[a][:runs], per_frame[b][:runs], lower_is_better=True, weights=frame_pairs,
                         confidence=0.95 if key in PRIMARIES else family_confidence(others), **effects[key])
            for key, (a, b, _) in ARM_PAIRS.items()}


def thesis_rows(metrics: dict, table: dict, runs_no_pixel: int) -> list[list]:
    """The rows of the table beside the thesis's Table 4.2 (``table``: its runs per arm)."""
    rows = []
    for r in range(max(runs_no_pixel, len(table["no_pixel"]))):
        row = [r + 1]
        for arm in ("no_pixel", "pixels", "control"):
            h = metrics["runs"][arm][r] if r < len(metrics["runs"][arm]) else None
            row += [f"{metrics['test_mae_m'][arm][r]:.3f}" if h else "", f"{h['best_epoch']} / {h['total_epochs']}" if h else ""]
            t = table.get(arm)
            if t is not None:
                row += [f"{t[r][0]:.3f} ({t[r][1]} / {t[r][2]})" if r < len(t) else ""]
        rows.append(row)
    return rows


def noise_comparisons(sweeps: dict, levels, runs: int, effects: dict) -> tuple:
    """D_d against its control under box noise, the first ``runs`` runs: the error averaged over
    the levels (the claim's primary, 95 %) and at each level (one Bonferroni family)."""
    pixels, control, weights = sweeps["pixels"]["per_frame"], sweeps["control"]["per_frame"][:runs], \
        sweeps["pixels"]["frame_pairs"]
    over = compare(pixels.mean(1), control.mean(1), lower_is_better=True, weights=weights, **effects)
    by_level = {level_key(k): compare(pixels[:, i], control[:, i], lower_is_better=True, weights=weights,
                                      confidence=family_confidence(len(levels)), **effects)
                for i, k in enumerate(levels)}
    return over, by_level


def closest_target(closest_runs: list, centroid_results: list, data, k_noise: float, seed: int,
                   same_offset: bool, close_m: float = 2.0) -> dict:
    """The no-pixel runs trained on the closest distance between the boxes, against the no-pixel
    runs of the same index trained on the distance between centres (``centroid_results``: their
    :func:`~.evaluation.evaluate` results): each run's test error on all pairs and on the pairs
    closer than ``close_m`` (``None`` where there is none)."""
    close = data.closest_m < close_m
    out = {"centroid_target": [], "closest_target": [], "closest_target_close_pairs": [],
           "centroid_target_close_pairs": []}
    for r, (model, _) in enumerate(closest_runs):
        on_closest = evaluate(model, data, k_noise, seed=seed, target="closest", same_offset=same_offset)
        on_centres = centroid_results[r]
        close_here = close[on_closest["pair_ids"]]
        out["closest_target"].append(on_closest["mae_d"])
        out["centroid_target"].append(on_centres["mae_d"])
        out["closest_target_close_pairs"].append(float(on_closest["err_d"][close_here].mean())
                                                 if close_here.any() else None)
        out["centroid_target_close_pairs"].append(float(on_centres["err_d"][close[on_centres["pair_ids"]]].mean())
                                                  if close_here.any() else None)
    return out


def mask_boxes(mask_runs: list, corner_per_frame, corner_mae: list, data, k_noise: float, seed: int,
               same_offset: bool, frame_pairs) -> dict:
    """The no-pixel runs trained on tight boxes of the visible pixels, against the corner-box runs of
    the same index (``corner_per_frame``, ``corner_mae``: theirs): each run's test error and the
    comparison (lower is better, 95 %, no claim)."""
    tested = [evaluate(m, data, k_noise, seed=seed, box_kind="mask", same_offset=same_offset) for m, _ in mask_runs]
    versus = compare([frame_errors(r, data.n_frames)[0] for r in tested], corner_per_frame, lower_is_better=True,
                     weights=frame_pairs)
    return {"corners": corner_mae, "mask": [r["mae_d"] for r in tested], "mask_vs_corners": versus.as_dict()}


def format_runs(values) -> str:
    """Each run's value for a table, in metres with three decimals, separated by commas
    (``"0.412, 0.455"``); ``"—"`` for a run whose value is undefined (``None``: no close pair)."""
    return ", ".join("—" if x is None else f"{x:.3f}" for x in values)
