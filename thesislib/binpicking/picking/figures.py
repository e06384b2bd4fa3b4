"""The figure of notebook 09: each policy's success against the objects it removed, and its
disturbance. The policies' colours are the book's palette (:data:`thesislib.style.PALETTE`): the
oracle the ground truth's, the GN ours, the baseline a prediction's, the depth rule an error's;
a closed-loop policy is drawn as a square (its bar hatched), a matched one as a diamond."""

from __future__ import annotations

import numpy as np

from ...style import PALETTE
from .policies import POLICY_NAMES

POLICY_COLOURS = {"oracle": PALETTE["gt"], "gn": PALETTE["ours"], "gn_closed": PALETTE["ours"],
                  "depth": PALETTE["error"], "baseline": PALETTE["pred"], "baseline_closed": PALETTE["pred"],
                  "baseline_matched": PALETTE["pred"], "gn_budget": PALETTE["ours"], "baseline_budget": PALETTE["pred"],
                  "random": PALETTE["muted"], "direct": PALETTE["no_action"],
                  "everything": PALETTE["muted"]}


def marker(policy: str) -> str:
    """The marker of ``policy``: a square closed-loop, a diamond at matched removals, a triangle at the
    oracle's budget, else a circle."""
    return "s" if "closed" in policy else "D" if "matched" in policy else "^" if "budget" in policy else "o"


def hatch(policy: str) -> str | None:
    """The hatch of ``policy``'s bar: closed-loop policies are hatched, the budget's dotted."""
    return "//" if "closed" in policy else ".." if "budget" in policy else None


def success_bounds(interval: dict) -> tuple[float, float]:
    """The bounds that a success rate's interval (:func:`~.simulation.mean_interval`) is drawn with:
    clipped to [0, 1], or the value itself where the interval is unbounded (no spread)."""
    if not np.isfinite(interval["low"]):
        return interval["value"], interval["value"]
    return max(0, interval["low"]), min(1, interval["high"])


def policies(scores: dict, names: dict[str, str] = POLICY_NAMES):
    """Left: each policy's success rate (with its interval) against its objects removed per
    episode; right: its disturbance per episode (``scores``: ``metrics["policies"]``)."""
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for p, m in scores.items():
        i = m["success_interval"]
        low, high = success_bounds(i)
        ax.errorbar(m["removed"], i["value"], yerr=[[i["value"] - low], [high - i["value"]]], fmt=marker(p),
                    color=POLICY_COLOURS[p], capsize=3, label=names[p])
        bx.bar(names[p], m["disturbance_m"], color=POLICY_COLOURS[p], hatch=hatch(p))
    ax.set(xlabel="objects removed per episode", ylabel="success rate", ylim=(-0.05, 1.05))
    ax.legend(fontsize=7)
    bx.set(ylabel="disturbance per episode (m)")
    bx.tick_params(axis="x", rotation=60, labelsize=7)
    fig.tight_layout()
    return fig


DOSE_STYLES = {("near", "fn"): ("v", "-"), ("near", "fp"): ("^", "--"), ("far", "fn"): ("s", ":"),
               ("far", "fp"): ("D", "-.")}  # marker and line per condition, readable without colour


def dose_response(dose: dict):
    """Notebook 09's dose–response (``dose``: ``metrics["dose_response"]``): left, success against
    the injected rate per condition, with intervals; right, success against the perturbed graph's
    mean F1 (the oracle's graph at F1 = 1)."""
    import matplotlib.pyplot as plt

    from .dose import CONDITION_NAMES

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    base = dose["oracle"]["success"]["value"]
    for (region, error), (mark, line) in DOSE_STYLES.items():
        rows = dose[f"{region}_{error}"]
        colour = PALETTE["error"] if region == "near" else PALETTE["muted"]
        rates, f1 = [0.0] + [r["rate"] for r in rows], [1.0] + [r["f1"] for r in rows]
        y = [base] + [r["success"]["value"] for r in rows]
        bounds = [(base, base)] + [success_bounds(r["success"]) for r in rows]
        err = [[v - lo for v, (lo, _) in zip(y, bounds)], [hi - v for v, (_, hi) in zip(y, bounds)]]
        ax.errorbar(rates, y, yerr=err, fmt=mark, linestyle=line, color=colour, capsize=3,
                    label=CONDITION_NAMES[(region, error)])
        bx.plot(f1, y, marker=mark, linestyle=line, color=colour)
    ax.set(xlabel="injected rate (per true edge of the region)", ylabel="success rate", ylim=(-0.05, 1.05))
    bx.set(xlabel="edge F1 of the perturbed graph (Section 3.5)")
    bx.invert_xaxis()
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
