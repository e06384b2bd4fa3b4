"""Where the close calls are, measured against a reference (notebook 08, beyond the thesis).

A map of estimated close calls that agrees with the truth's only where traffic is dense says
nothing a traffic count does not: both follow the exposure. :func:`agreement_over_exposure`
therefore sets the estimated map's agreement with the truth beside the agreement of the
**exposure map** (the density of the midpoints of every detected pair, close call or not), over
the cells that traffic reaches; the excess is what the estimator adds. :func:`error_at_closest_approach`
measures the place of each matched close call at the *true* time of closest approach, so that an
estimator that finds the right place a second late is not charged for the vehicles' travel.
"""

from __future__ import annotations

import numpy as np

from ...arguments import number
from .pipeline import cell_counts, map_agreement, smooth


def agreement_from_counts(events: np.ndarray, truth: np.ndarray, exposure: np.ndarray, floor: float = 0.05,
                          sigma_cells: float = 1.0) -> dict:
    """:func:`agreement_over_exposure` from the three maps' :func:`cell_counts` (smoothed here)."""
    number("floor", floor, low=0, high=1)
    estimated, truth, exposure = (smooth(c, sigma_cells) for c in (events, truth, exposure))
    exposed = exposure >= floor * exposure.max() if exposure.max() > 0 else np.zeros(exposure.shape, bool)
    if exposed.sum() < 3:
        return {"agreement": float("nan"), "exposure_agreement": float("nan"), "excess": float("nan"),
                "cells": int(exposed.sum())}
    agreement = map_agreement(estimated[exposed], truth[exposed])
    reference = map_agreement(exposure[exposed], truth[exposed])
    return {"agreement": agreement, "exposure_agreement": reference, "excess": agreement - reference,
            "cells": int(exposed.sum())}


def agreement_over_exposure(event_xy, truth_xy, exposure_xy, extent, cell_m: float = 2.5,
                            floor: float = 0.05) -> dict:
    """The correlation of the estimated events' map with the truth's (``agreement``) and of the
    exposure map with the truth's (``exposure_agreement``), over the cells whose exposure is at
    least ``floor`` of its largest, and ``excess`` = their difference (``nan`` when a map is flat
    there); ``cells``: how many cells took part. The maps are :func:`~thesislib.traffic.close_calls.pipeline.heatmap`'s."""
    return agreement_from_counts(*(cell_counts(p, extent, cell_m) for p in (event_xy, truth_xy, exposure_xy)),
                                 floor=floor)


def error_at_closest_approach(series: list[dict], events: list[dict], matches, truth: list[dict], times: np.ndarray,
                              tolerance_s: float = 0.5) -> list[float]:
    """For each matched ``(estimated, true)`` close call, the distance in metres between the
    estimated midpoint of the pair at the true time of closest approach (the true event's ``t_min``)
    and the true midpoint then; a pair not seen within ``tolerance_s`` of that time, or an
    estimator without positions, gives no value."""
    by_tracks = {s["tracks"]: s for s in series}
    errors = []
    for e, g in matches:
        s = by_tracks.get(events[e]["tracks"])
        if s is None or s["xy"] is None:
            continue
        t = times[np.asarray(s["frames"])]
        k = int(np.argmin(np.abs(t - truth[g]["t_min"])))
        if abs(t[k] - truth[g]["t_min"]) <= tolerance_s + 1e-9:
            errors.append(float(np.linalg.norm(np.subtract(s["xy"][k], truth[g]["xy"]))))
    return errors
