"""Figures of simulated scenes: graphs over images, overlaps, enlarged crops."""

from __future__ import annotations

import matplotlib.patches as mpatches
import numpy as np

from ...graphs.plot import draw_graph
from ...style import PALETTE


def draw_scene(ax, scene: dict, edges=None, title=None, labels=None):
    """The image with every vertex's box and the obstruction graph drawn over it."""
    ax.imshow(scene["rgb"])
    edges = scene["edges"] if edges is None else edges
    names = labels if labels is not None else [chr(65 + k) if k < 26 else str(k) for k in range(len(scene["boxes"]))]
    draw_graph(ax, scene["boxes"], edges, labels=names, color="#ffeb3b", image_size=scene["rgb"].shape[0], title=title)
    ax.grid(False)


def draw_overlap(ax, scene: dict, i: int, j: int, title=None):
    """Amodal masks of ``i`` (blue) and ``j`` (orange), their overlap, and in red the part of the
    overlap hidden by other objects (an occluded boundary)."""
    vis = scene["visible_masks"]
    others = vis[[k for k in range(len(vis)) if k not in (i, j)]].any(0) if len(vis) > 2 else np.zeros_like(vis[0])
    overlap = scene["amodal_masks"][i] & scene["amodal_masks"][j]
    grey = scene["rgb"].astype(float).mean(-1, keepdims=True) / 255
    img = np.repeat(0.25 + 0.5 * grey, 3, axis=-1)  # a muted grey background makes the masks stand out
    for mask, colour in ((scene["amodal_masks"][i], PALETTE["pred"]), (scene["amodal_masks"][j], PALETTE["ours"]),
                         (overlap & others, PALETTE["error"])):
        rgb = np.array([int(colour[k:k + 2], 16) / 255 for k in (1, 3, 5)])
        img[mask] = 0.35 * img[mask] + 0.65 * rgb
    ax.imshow(img)
    ax.set_xticks([]); ax.set_yticks([]); ax.grid(False)
    if title:
        ax.set_title(title, fontsize=9)


def draw_crop(ax, scene: dict, i: int, j: int, margin: int = 6, title=None):
    """An enlarged crop around the pixels where ``i`` occludes ``j``, with those pixels outlined."""
    region = scene["visible_masks"][i] & scene["amodal_masks"][j]
    rows, cols = np.nonzero(region)
    if not len(rows):
        ax.set_axis_off()
        return
    y0, y1 = max(rows.min() - margin, 0), rows.max() + margin + 1
    x0, x1 = max(cols.min() - margin, 0), cols.max() + margin + 1
    ax.imshow(scene["rgb"][y0:y1, x0:x1], extent=(x0, x1, y1, y0), interpolation="nearest")
    ax.contour(np.arange(x0, x0 + region[y0:y1, x0:x1].shape[1]) + 0.5, np.arange(y0, y0 + region[y0:y1, x0:x1].shape[0]) + 0.5,
               region[y0:y1, x0:x1].astype(float), levels=[0.5], colors=[PALETTE["error"]], linewidths=1.2)
    ax.set_xticks([]); ax.set_yticks([]); ax.grid(False)
    if title:
        ax.set_title(title, fontsize=9)


def crop_rectangle(ax, scene: dict, i: int, j: int, margin: int = 6):
    """Outline, on the full image, the window :func:`draw_crop` enlarges."""
    region = scene["visible_masks"][i] & scene["amodal_masks"][j]
    rows, cols = np.nonzero(region)
    if len(rows):
        ax.add_patch(mpatches.Rectangle((cols.min() - margin, rows.min() - margin), np.ptp(cols) + 2 * margin + 1,
                                        np.ptp(rows) + 2 * margin + 1, fill=False, edgecolor=PALETTE["error"], lw=1.5))
