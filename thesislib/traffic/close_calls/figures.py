"""The figures of notebook 08: the plan of the crossing with the true close calls, the maps of where
the close calls are, and the ROC curves of their anticipation. Each function draws one figure and
returns it; the notebook shows it. The estimators' colours are the book's palette
(:data:`thesislib.style.PALETTE`): the distance module is ours, the oracle the ground truth's."""

from __future__ import annotations

import numpy as np

from ...style import PALETTE
from .report import LABELS, LOCATED, PREDICTORS, plan_extent
from .pipeline import roc_curve

COLOURS = {"distance_module": PALETTE["ours"], "homography": PALETTE["pred"], "pixel_gap": PALETTE["error"],
           "oracle": PALETTE["gt"]}  # the predictors without a colour of their own are muted
LINES = {"learned": "--", "ttc_then_distance": ":"}  # the predictors beyond the estimators' TTC rules; others solid


def plan(splits, camera, ttc_s: float, split: str = "test"):
    """The paths through the crossing (grey), the camera (a triangle) and the true close calls of
    ``split`` (of an :class:`~.experiment.Splits`) at their place, coloured by their smallest TTC up
    to ``ttc_s``."""
    import matplotlib.pyplot as plt

    events = [e for t in splits.truths[split] for e in t]
    fig, ax = plt.subplots(figsize=(6.2, 5.6))
    for path in splits.sequences[split][0][0].paths:
        ax.plot(*path.points.T, color="0.8", lw=0.8, zorder=1)
    if events:
        xy = np.array([e["xy"] for e in events])
        dots = ax.scatter(xy[:, 0], xy[:, 1], c=[e["ttc_min"] for e in events], cmap="viridis_r", vmin=0,
                          vmax=ttc_s, s=30, zorder=3, edgecolor="k", lw=0.3)
        fig.colorbar(dots, ax=ax, label="smallest TTC (s)")
    ax.plot(*camera.position[:2], "k^", ms=9, label="camera")
    x0, x1, y0, y1 = plan_extent()
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set(xlabel="x (m)", ylabel="y (m)")
    ax.legend(loc="upper right")
    return fig


def maps(grids: dict, located=LOCATED, extent=None):
    """The truth's map, the exposure map and each estimator's of ``located`` side by side
    (``grids``: :func:`~.report.location_scores`' ``"maps"``), over ``extent`` (default
    :func:`~.report.plan_extent`)."""
    import matplotlib.pyplot as plt

    extent = plan_extent() if extent is None else extent
    shown = [("truth", grids["truth"]), ("exposure", grids["exposure"])] + [(LABELS[e], grids[e]) for e in located]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.3 * len(shown), 3.4))
    for ax, (name, grid) in zip(axes, shown):
        ax.imshow(grid.T, origin="lower", extent=extent, cmap="magma")
        ax.set_title(name)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    fig.tight_layout()
    return fig


def roc(onsets: dict, lead_s: float = 1.0, run: int = 0):
    """The ROC curve of every predictor of :data:`~.report.PREDICTORS` on the onset candidates of
    run ``run`` at lead ``lead_s`` (``onsets[predictor][lead]``: :func:`~.report.onset_sets`), the
    candidates of every test sequence pooled; a predictor without both classes is left out."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4.4))
    for p in PREDICTORS:
        scores = np.concatenate([c["scores"] for c in onsets[p][lead_s][run]])
        labels = np.concatenate([c["labels"] for c in onsets[p][lead_s][run]])
        if labels.any() and (~labels).any():
            ax.plot(*roc_curve(scores, labels), color=COLOURS.get(p, PALETTE["muted"]),
                    label=LABELS.get(p, p.replace("_", " ")), ls=LINES.get(p, "-"))
    ax.plot([0, 1], [0, 1], color="0.7", ls=":")
    ax.set(xlabel="false-positive rate", ylabel="true-positive rate")
    ax.legend(loc="lower right")
    return fig
