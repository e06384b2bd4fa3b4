"""The figures of notebook 03, from its metrics (the book's style, :mod:`thesislib.style`)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..relations.arms import MODEL_KINDS
from ..relations.protocol import CURVE_SETS
from .tables import MODEL_NAMES, bin_centres, input_name


FAMILY_COLOURS = {"bin": "pred", "table": "ours"}  # the palette's colours; any other source is muted


MODEL_COLOURS = {"gn": "pred", "baseline": "ours"}


def _family_colour(family: str) -> str:
    from ...style import PALETTE

    return PALETTE[FAMILY_COLOURS.get(family, "muted")]


def detector_figure(detectors: dict, by_visibility: dict, families: Sequence[str], image_size: int,
                    fragment_pixels: int):
    """Left: each detector's AP at IoU 0.5 on its held-out training scenes against its training time,
    per family (``detectors``: ``metrics["detector"]``). Right: the share of the validation scenes'
    objects a kept box finds, by visible pixels (``by_visibility``: its ``edges`` and, per family
    where known, :func:`recall_by_visibility`), with ``fragment_pixels`` (at 256 px) dotted."""
    import matplotlib.pyplot as plt

    from ...style import PALETTE

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for v, info in detectors.items():
        for family in families:
            points = [(c["seconds"], c[family]) for c in info["curve"] if family in c]
            ax.plot(*zip(*points) if points else ([], []), "o-" if v == "rgb" else "s--",
                    color=_family_colour(family), label=f"{family}, {input_name(v)}")
    ax.set(xlabel=f"training time (s, {detectors['rgb']['device']})", ylabel="AP at IoU 0.5 (held-out training scenes)",
           ylim=(0, 1))
    ax.legend(fontsize=8)
    edges = np.asarray(by_visibility["edges"])
    for family in (f for f in families if f in by_visibility):
        shown = [(c, r) for c, r in zip(bin_centres(edges, image_size), by_visibility[family]["recall"])
                 if r is not None]
        bx.plot(*zip(*shown), "o-", color=_family_colour(family), label=family)
    bx.axvline(fragment_pixels * (image_size / 256) ** 2, color=PALETTE["muted"], ls=":")
    bx.set(xscale="log", xlabel="visible pixels of the object", ylabel="share found by a kept box (validation)",
           ylim=(0, 1))
    bx.legend(fontsize=8)
    return fig


def detections_figure(data: dict, records: dict, families: Sequence[str]):
    """The first test scene of each family with its ground-truth boxes (solid) and the detector's
    kept boxes (dashed)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from ...style import PALETTE

    fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 5), squeeze=False)
    for ax, family in zip(axes[0], families):
        d, rec = data[family], records[family]["test"][0]
        ax.imshow(d["images"][d["test"]][0, :3].permute(1, 2, 0).numpy())
        for boxes, colour, line in ((rec.boxes.numpy(), PALETTE["gt"], "-"), (rec.pred_boxes, PALETTE["pred"], "--")):
            for x1, y1, x2, y2 in boxes:
                ax.add_patch(Rectangle((x1, y1), x2 - x1, y2 - y1, fill=False, lw=1.4, ls=line, color=colour))
        ax.set_title(f"{family}: {len(rec.boxes)} objects, {len(rec.pred_boxes)} boxes kept")
        ax.axis("off")
    axes[0][0].plot([], [], color=PALETTE["gt"], label="ground truth")
    axes[0][0].plot([], [], color=PALETTE["pred"], ls="--", label="detector")
    axes[0][0].legend(loc="lower left")
    return fig


def curves_figure(curves: dict, trivial: dict, families: Sequence[str], runs: int):
    """F1 along training of both models on each family (``curves``: ``metrics["curves"]``): the mean
    of the runs with the range between the lowest and highest shaded, and the all-positive
    predictor's F1 with ground-truth boxes (``trivial``: ``metrics["trivial"]``) as a grey line."""
    import matplotlib.pyplot as plt

    from ...style import PALETTE

    styles = {"train": "-", "val_pred_boxes": ":", "val_gt_boxes": "--"}
    names = {"train": "training", "val_pred_boxes": "validation (pred. boxes)", "val_gt_boxes": "validation (GT boxes)"}
    fig, axes = plt.subplots(1, len(families), figsize=(6.2 * len(families), 4.4), squeeze=False)
    for ax, family in zip(axes[0], families):
        for kind in MODEL_KINDS:
            x, colour = curves[family][kind][0]["iterations"], PALETTE[MODEL_COLOURS[kind]]
            for s in CURVE_SETS:
                y = np.array([c[s] for c in curves[family][kind]])
                ax.plot(x, y.mean(0), styles[s], color=colour, label=f"{MODEL_NAMES[kind]}, {names[s]}")
                ax.fill_between(x, y.min(0), y.max(0), color=colour, alpha=0.15, lw=0)
        ax.axhline(trivial[family]["gt"]["all_positive"]["f1"], color=PALETTE["muted"], lw=1)
        ax.set(title=f"{family} ({runs} runs)", ylabel="F1", ylim=(0, 1), xlabel="training iteration (batches of 4 scenes)")
    axes[0][0].legend(fontsize=8, loc="upper left")
    return fig


def timing_figure(timing: dict, device: str):
    """:func:`prediction_times` on log-log axes, with the fitted power laws."""
    import matplotlib.pyplot as plt

    from ...style import PALETTE

    fig, ax = plt.subplots(figsize=(6, 4))
    for kind in MODEL_KINDS:
        colour = PALETTE[MODEL_COLOURS[kind]]
        ax.loglog(timing["objects"], np.array(timing["seconds"][kind]) * 1e3, "o", color=colour, label=MODEL_NAMES[kind])
        if fit := timing["fit"][kind]:
            n = np.linspace(timing["fit_from_objects"], max(timing["objects"]), 50)
            ax.loglog(n, fit["a"] * n ** fit["k"] * 1e3, "-", color=colour, alpha=0.6, label=f"fit: ∝ n^{fit['k']:.2f}")
    ax.set(xlabel="visible objects n", ylabel=f"prediction time (ms, {device})")
    ax.legend()
    return fig
