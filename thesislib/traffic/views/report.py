"""What notebook 07 reports from its runs: test errors per arm and pose set, the generalisation gaps,
their comparisons and the convergence checks.

The design (``thesislib.traffic.views.modules``): each run k trains every arm on frames of the seen
poses, and the reference arms also on frames of every pose band (the all-poses pool, the same scenes
seen by other cameras). An arm's **generalisation gap** on a pose set is its test error when
trained on seen poses minus its error when trained on all: what it loses for never having seen those
poses. The thesis's argument (Section 4.3) predicts a smaller gap for a view that does not depend
on where the camera stands; the test is planar's gap minus each view's gap, paired by run and frame
(``gap_<arm>_vs_planar_<pose_set>``). Beside it, each view's gain over the ``rays_only`` control
(``<arm>_vs_rays_only_<pose_set>``) says whether a pixel branch helps at all, and the views' main
effects (``<arm>_vs_planar_<pose_set>``) keep the earlier question on the page.

**The gate.** A view whose pixels carry nothing has nothing to lose under a new camera, so a small
gap alone says nothing. A gap comparison is therefore tested only where both of its views beat the
rays-only control on seen poses (``<view>_vs_rays_only_seen``, each at 95 %, outside the family:
the view's error lower, the interval above 0, :func:`passes`); otherwise it is kept, its
interval shown, and gated (``Comparison.gated``: ``inconclusive``, with the reason). The rays-only
arm's own gap against planar's is a reference and needs only planar's gate.

**The pose sets** (:data:`TEST_SETS`): besides seen, unseen and extrapolated poses (height and pitch
both beyond the seen bands), ``steeper`` and ``taller`` are the seen test cameras with only the
pitch or only the height extrapolated (:data:`~thesislib.traffic.sim.poses.SHIFTED`): a rotation
about the camera's centre, which the thesis's argument is about, and a translation, which it is not.
They read gaps only; the views are compared with each other on :data:`MAIN_SETS`.
"""

from __future__ import annotations

import math

import time

import numpy as np

from ...stats import EXPLORATORY, Comparison, compare, family_confidence, power, run_spread_bounds, runs_to_decide
from ...style import span
from ..chapters import VIEW_LABELS, view_comparison_label
from ..distance import evaluate, frame_errors
from .modules import TEST_POSE_SETS, arm_module

TEST_SETS = TEST_POSE_SETS
GAP_SETS = TEST_SETS[1:]  # where a gap can show: the poses that seen-trained arms never saw
MAIN_SETS = TEST_SETS[:3]  # where the views are compared with each other (the split sets read gaps only)
CONTROL = "rays_only"  # the arm without pixels: its own gap is a reference, never gated
GATE_TEST = "seen"  # a view's gate: it beats rays only on these poses
PRIMARY = "gap_spherical_vs_planar_extrapolated"
LATE = 0.9  # a best epoch past this share of the most epochs: the run may not have converged
LABELS = VIEW_LABELS
COMPARATOR = {"whole_frame": "whole_frame_planar"}  # a gap's planar comparator (else planar crops)


def score_runs(planned, results, tests: dict, params: dict, image_size, device: str) -> dict:
    """Every run scored on every test set with the same noise draws: ``{(arm, poses, run): {"history",
    "per_frame": {set: (frames,)}, "mae_m": {set}, "position_mae_m": {set}, "pairs": {set: the
    per-pair errors}, "predict_ms": float}}``;
    ``planned`` is :func:`~thesislib.traffic.views.modules.planned_view_runs`' list of
    ``(label, job)``, ``results`` the jobs' outputs in that order. Each run's module is its arm's
    :func:`~thesislib.traffic.views.modules.arm_module` (of ``params``, for frames of ``image_size``,
    on ``device``) with the run's weights, tested under the box noise ``params["k_noise"]`` drawn
    from the seed ``params["seed"] + 17``."""
    scored = {}
    for (label, _), result in zip(planned, results):
        model = arm_module(label[0], params, image_size, device)
        model.load_state_dict(result["state"])
        entry = {"history": result["history"], "per_frame": {}, "mae_m": {}, "position_mae_m": {}}
        start, pairs = time.perf_counter(), 0
        for name, data in tests.items():
            r = evaluate(model, data, params["k_noise"], seed=params["seed"] + 17)
            entry["per_frame"][name] = frame_errors(r, data.n_frames)[0]
            entry["mae_m"][name], entry["position_mae_m"][name] = r["mae_d"], (r["mae_a"] + r["mae_b"]) / 2
            entry.setdefault("pairs", {})[name] = {k: r[k] for k in ("err_a", "err_b", "err_d", "pair_ids")}
            pairs += len(r["err_d"])
        entry["predict_ms"] = 1000 * (time.perf_counter() - start) / max(pairs, 1)
        scored[label] = entry
    return scored


def box_half_angles_deg(data) -> np.ndarray:
    """Each vehicle's angle, in degrees, from its box's centre ray to its farthest corner ray (the
    clean boxes of ``data``, seen by each frame's camera): what a spherical view about the ray must
    resolve."""
    from .sampling import box_rays

    out = []
    for f, members in enumerate(data.frame_vehicles):
        if len(members):
            rays = box_rays(data.cameras[f], data.vehicles["box_corners"][members])
            out.append(np.degrees(np.arccos(np.clip((rays[:, 1:] * rays[:, :1]).sum(-1), -1, 1)).max(1)))
    return np.concatenate(out) if out else np.zeros(0)


def frame_weights(data) -> np.ndarray:
    """Each frame's number of pairs, over the frames that hold one: the weights of
    :func:`~thesislib.traffic.distance.frame_errors`' items."""
    counts = np.array([len(p) for p in data.frame_pairs])
    return counts[counts > 0]


def _runs(scored: dict, arm: str, poses: str) -> list[int]:
    return sorted(k for a, p, k in scored if a == arm and p == poses)


def errors_by_arm(scored: dict, poses: str, key: str = "mae_m") -> dict:
    """``{arm: {test set: [each run's error]}}`` of the arms trained on ``poses``."""
    arms = dict.fromkeys(a for a, p, _ in scored if p == poses)
    return {arm: {t: [float(scored[(arm, poses, k)][key][t]) for k in _runs(scored, arm, poses)] for t in TEST_SETS}
            for arm in arms}


IMPROVING = 0.01  # a late best epoch that beat the best before it by more than this share: still improving


def convergence(scored: dict, epochs: int) -> dict:
    """Per arm and poses trained on, each run's best validation error, best epoch, epochs run,
    whether its best epoch fell in the last 10 % of the most epochs (``late``) and whether it was
    then still improving (``improving``: its best in those epochs lower than its best before them
    by more than 1 %). With one cosine period the learning rate ends near zero, so a late best
    epoch alone is expected even of a converged run; ``improving`` is the sign that it was not."""
    out = {}
    for (arm, poses, k), entry in sorted(scored.items()):
        h = entry["history"]
        curve = np.asarray(h["val"]["err_d"], dtype=float)
        cut = int(np.floor(LATE * epochs))
        improving = bool(len(curve) > cut > 0 and curve[cut:].min() < (1 - IMPROVING) * curve[:cut].min())
        out.setdefault(f"{arm}/{poses}", []).append(
            {"run": k, "val_mae_m": float(h["best_val_mae_m"]), "best_epoch": int(h["best_epoch"]),
             "epochs_run": int(h.get("epochs_run", h["total_epochs"])), "late": bool(h["best_epoch"] > LATE * epochs),
             "improving": improving})
    return out


def _paired(scored, a: tuple, b: tuple, test: str):
    """The per-frame errors ``(runs, frames)`` of two (arm, poses) arms over the runs both have."""
    runs = sorted(set(_runs(scored, *a)) & set(_runs(scored, *b)))
    grab = lambda arm: np.array([scored[arm + (k,)]["per_frame"][test] for k in runs])
    return grab(a), grab(b)


def _gap_runs(scored, arm: str, base: str) -> list[int]:
    """The runs where both arms have a seen and an all-poses run."""
    return sorted(set.intersection(*(set(_runs(scored, a, p)) for a in (arm, base) for p in ("seen", "all"))))


def _gaps(scored, arm: str, test: str, runs: list[int]) -> np.ndarray:
    return np.array([scored[(arm, "seen", k)]["per_frame"][test] - scored[(arm, "all", k)]["per_frame"][test]
                     for k in runs])


def view_comparisons(scored: dict, weights: dict, effects: dict) -> dict[str, Comparison]:
    """Every comparison of notebook 07 (:mod:`thesislib.stats`): the gaps against planar's on the
    pose sets of :data:`GAP_SETS` (``gap_<arm>_vs_planar_<set>``; :data:`PRIMARY` at 95 %), each view
    against ``rays_only`` and against ``planar`` on every test set, and planar with rays against
    planar with pixel coordinates; the secondary ones as one family (Bonferroni). ``weights`` maps a
    test set to its frames' pair counts, ``effects`` is the claim's δ and Δ."""
    reference = sorted({a for a, p, _ in scored if p == "all"})
    todo = {}
    for arm in reference:
        base = COMPARATOR.get(arm, "planar")
        if arm in ("planar", "whole_frame_planar") or base not in reference:
            continue
        runs = _gap_runs(scored, arm, base)
        for test in GAP_SETS:
            todo[f"gap_{arm}_vs_{base}_{test}"] = (_gaps(scored, arm, test, runs), _gaps(scored, base, test, runs), test)
    seen_arms = {a for a, p, _ in scored if p == "seen"}
    gated_arms = {a for name in todo for a in gap_arms(name)} - {CONTROL}
    pairs = [(v, "rays_only") for v in ("planar", "normalised", "spherical", "whole_frame")] + \
        [(v, "rays_only") for v in sorted(gated_arms - {"planar", "normalised", "spherical", "whole_frame"})] + \
        [(v, "planar") for v in ("normalised", "spherical")] + [("whole_frame", "whole_frame_planar"),
                                                                ("planar", "planar_pixel_coords")]
    for a, b in pairs:
        if a in seen_arms and b in seen_arms:
            for test in MAIN_SETS:
                todo[f"{a}_vs_{b}_{test}"] = _paired(scored, (a, "seen"), (b, "seen"), test) + (test,)
    gates = {gate_name(a) for a in gated_arms}
    # the family: the secondary comparisons with two or more runs (a single run's row is exploratory)
    family = family_confidence(max(sum(len(b) >= 2 for n, (b, _, _) in todo.items() if n != PRIMARY and n not in gates),
                                   1))
    out = {name: compare(better, worse, lower_is_better=True, weights=weights[test], **effects,
                         confidence=0.95 if name == PRIMARY or name in gates else family)
           for name, (better, worse, test) in todo.items()}
    for name in [n for n in out if n.startswith("gap_")]:
        failing = [a for a in gap_arms(name) if a != CONTROL and not passes(out.get(gate_name(a)))]
        out[name] = out[name].gate(not failing, "the gate: " + " and ".join(LABELS[a] for a in failing)
                                   + f" not shown to beat rays only on {GATE_TEST} poses")
    return out


def passes(gate: Comparison | None) -> bool:
    """Whether a view passes its gate: its comparison with rays only on seen poses exists, carries a
    verdict (not one run's exploratory row) and its interval lies above 0 (the view's error lower)."""
    return gate is not None and gate.verdict != EXPLORATORY and bool(gate.low > 0)


def gate_name(arm: str) -> str:
    """The comparison that gates ``arm``'s generalisation gap (the module's doc)."""
    return f"{arm}_vs_rays_only_{GATE_TEST}"


def gap_arms(name: str) -> tuple[str, ...]:
    """The two views of a gap comparison ``gap_<arm>_vs_<base>_<set>``; ``()`` for another name."""
    if not name.startswith("gap_"):
        return ()
    arm, base = name[len("gap_"):].rsplit("_", 1)[0].split("_vs_")
    return arm, base


def gates(comparisons: dict) -> dict[str, dict]:
    """Per view whose gap is compared: its gate's verdict and whether it passed (the results file's
    ``gates``)."""
    arms = sorted({a for name in comparisons for a in gap_arms(name)} - {CONTROL})
    return {a: {"comparison": gate_name(a), "verdict": comparisons[gate_name(a)].verdict if gate_name(a) in comparisons
                else None, "passed": passes(comparisons.get(gate_name(a)))}
            for a in arms}


def comparison_rows(comparisons: dict) -> list[list]:
    """The comparisons' table rows: what, test poses, effect, interval, runs, verdict."""
    gate_rows = {gate_name(a) for n in comparisons for a in gap_arms(n)}
    return [[view_comparison_label(name).rsplit(", ", 1)[0] + (" (primary)" if name == PRIMARY else
                                                               " (a gate, 95 %)" if name in gate_rows else ""),
             name.rsplit("_", 1)[1], f"{c.effect:+.3f}", f"[{c.low:+.3f}, {c.high:+.3f}]", c.n,
             c.verdict + (f" (not tested: {c.gated})" if c.gated else "")]
            for name, c in comparisons.items()]


def mean_span(values) -> str:
    """``mean (min–max)`` of the runs' values, two decimals (:func:`thesislib.style.span`)."""
    return f"{np.mean(values):.2f} ({span(values, 2)})" if len(values) else "—"


def off_axis(scored: dict, tests: dict, edges) -> dict:
    """Per arm trained on seen poses and test set, the distance error in bins of the larger off-axis
    angle of each pair, pooled over the runs: ``{arm: {set: {"edges_deg", "distance_mae_m", "pairs"}}}``."""
    from ..distance import error_by_off_axis_angle

    out = {}
    for arm in dict.fromkeys(a for a, p, _ in scored if p == "seen"):
        for name, data in tests.items():
            bins = [error_by_off_axis_angle(scored[(arm, "seen", k)]["pairs"][name], data, data.cameras[0], edges)
                    for k in _runs(scored, arm, "seen")]
            pairs = np.array([b["pairs"] for b in bins])
            sums = np.array([[0.0 if m is None else m * n for m, n in zip(b["distance_mae_m"], b["pairs"])] for b in bins])
            error = [float(s / n) if n else None for s, n in zip(sums.sum(0), pairs.sum(0))]
            out.setdefault(arm, {})[name] = {"edges_deg": list(edges), "distance_mae_m": error,
                                             "pairs": pairs.sum(0).tolist()}
    return out


def cost(scored: dict) -> dict:
    """Per arm (trained on seen poses): seconds per training epoch and milliseconds of prediction per pair."""
    out = {}
    for arm in dict.fromkeys(a for a, p, _ in scored if p == "seen"):
        entries = [scored[(arm, "seen", k)] for k in _runs(scored, arm, "seen")]
        out[arm] = {"seconds_per_epoch": float(np.mean([e["history"]["seconds"] / e["history"].get(
                        "epochs_run", e["history"]["total_epochs"]) for e in entries])),
                    "predict_ms_per_pair": float(np.mean([e["predict_ms"] for e in entries]))}
    return out


def full_sizing(comparison: Comparison | None, runs: int, test_frames: int, test_frames_here: int) -> dict:
    """What ``runs`` runs per arm and ``test_frames`` test frames per pose set (the ``full``
    profile's; this build has ``test_frames_here``) would give ``comparison`` if the spread seen here
    held, its run part shrinking with the runs and its item part with the items (the frames that
    hold a pair, scaled with the frames; :func:`thesislib.stats.power`,
    :func:`thesislib.stats.runs_to_decide`): the chance of an interval above 0 if the true effect
    were δ, its range (``power_range``) if the run variance were at either end of its 80 % interval
    (:func:`thesislib.stats.run_spread_bounds`: five runs estimate it poorly), the runs for a power of
    0.8 and the runs at which every outcome would be decided. Without a comparison (the primary one
    is not run when the spherical arm is not a reference arm) the figures are ``None``."""
    none = {"runs": int(runs), "items": None, "runs_here": None, "items_here": None, "smallest_effect": None,
            "power_at_delta": None, "power_range": None, "runs_to_decide": None, "runs_for_power_0_8": None}
    if comparison is None:
        return none
    items = max(1, round(comparison.items * test_frames / test_frames_here))
    at = lambda r, scale=1.0: power(comparison, r, items=items, run_scale=scale)
    if at(2) is None:
        return none
    bounds = run_spread_bounds(comparison)
    decide = runs_to_decide(comparison, items=items)  # stats.NEVER (an infinity JSON cannot hold): "never"
    return {"runs": int(runs), "items": items, "runs_here": comparison.n, "items_here": comparison.items,
            "smallest_effect": comparison.smallest_effect, "power_at_delta": at(runs),
            "power_range": [at(runs, bounds[1]), at(runs, bounds[0])],
            "runs_to_decide": "never" if decide is not None and math.isinf(decide) else decide,
            "runs_for_power_0_8": next((r for r in range(2, 10_001) if at(r) >= 0.8), None)}


def sizing_text(sizing: dict, unit: str = "m") -> str:
    """Two sentences of :func:`full_sizing`'s figures."""
    if sizing["power_at_delta"] is None:
        return ("This build cannot size the `full` profile: its primary comparison is missing, or has fewer "
                "than two runs or no δ.")
    count = lambda r: ("no number of runs (only more test frames would)" if r in ("never", math.inf)  # stats.NEVER
                       else "more than 10,000" if r is None or r >= 10_000 else f"{r:,}")
    low, high = sizing["power_range"]
    return (f"If the spread of this build ({sizing['runs_here']} runs, {sizing['items_here']} test frames) held, "
            f"the `full` profile's {sizing['runs']} runs per arm on {sizing['items']} test frames would put the "
            f"interval above 0 with probability {sizing['power_at_delta']:.2f} if the true effect were "
            f"δ = {sizing['smallest_effect']:g} {unit} ({low:.2f} to {high:.2f} if the run spread were at either "
            f"end of its 80 % interval). A power of 0.8 would take {count(sizing['runs_for_power_0_8'])} runs per "
            f"arm there, and deciding every outcome {count(sizing['runs_to_decide'])}.")


def _bands(intervals) -> str:
    return ", ".join(f"{a:.0f}–{b:.0f}" for a, b in intervals)


def data_table(data: dict) -> tuple[list, list]:
    """Header and rows of the data sets' table from ``metrics["data"]``."""
    return (["data set", "poses", "frames", "pairs of detected vehicles", "height bands (m)", "pitch bands (°)"],
            [[name, v["poses"], v["frames"], v["pairs"], _bands(v["height_m"]), _bands(v["pitch_deg"])]
             for name, v in data.items()])


def rates_table(rates: dict) -> tuple[list, list]:
    """Header and rows of the learning-rate pilot from :func:`~thesislib.traffic.views.modules.chosen_rates`."""
    grid = sorted({lr for r in rates.values() for lr in r["val_mae_m"]})
    return (["arm", *[f"pilot's validation error at {lr:g} (m)" for lr in grid], "chosen"],
            [[LABELS[a], *[f"{r['val_mae_m'][lr]:.2f}" for lr in grid], f"{r['lr']:g}"] for a, r in rates.items()])


def errors_table(metrics: dict) -> tuple[list, list]:
    """Header and rows of every arm's test error per pose set, trained on seen poses and on all."""
    rows = [[LABELS[a], poses, *[mean_span(v[t]) for t in TEST_SETS]]
            for poses, key in (("seen", "mae_m"), ("all", "mae_m_all_poses")) for a, v in metrics[key].items()]
    return ["arm", "trained on poses", *[f"test MAE, {t} poses (m): mean (runs)" for t in TEST_SETS]], rows


def convergence_table(convergence: dict) -> tuple[list, list]:
    """Header and rows of each arm's best epochs, epochs run, late runs and runs still improving."""
    which = lambda runs, key: ", ".join(f"run {r['run']}" for r in runs if r.get(key)) or "none"
    return (["arm / poses", "best epochs", "epochs run", "best in the last 10 %", "still improving there (> 1 %)"],
            [[arm, ", ".join(str(r["best_epoch"]) for r in runs), ", ".join(str(r["epochs_run"]) for r in runs),
              which(runs, "late"), which(runs, "improving")] for arm, runs in convergence.items()])


def cost_table(metrics: dict, rates: dict) -> tuple[list, list]:
    """Header and rows of each arm's size, learning rate and cost."""
    return (["arm", "parameters", "learning rate", "training: s per epoch", "prediction: ms per pair"],
            [[LABELS[a], f"{metrics['param_counts'][a]['module']:,}", f"{rates[a]['lr']:g}",
              f"{c['seconds_per_epoch']:.2f}", f"{c['predict_ms_per_pair']:.2f}"] for a, c in metrics["cost"].items()])
