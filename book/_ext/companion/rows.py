"""The claims' rows of this build (:func:`thesislib.claims.comparison_rows`) and their numbers as
the tables and the forest plot write them: signed effects, sizes, runs per arm, intervals, δ and Δ."""

from __future__ import annotations

import math
from pathlib import Path

from .cache import _profile


def _load_rows(env, kind: str | None = None):
    """This build's rows of :func:`thesislib.claims.comparison_rows` (of ``kind``, or all), with the
    profile and the two sets of results files they came from."""
    from thesislib.claims import comparison_rows
    from thesislib.results import build_results, load_results

    root = Path(env.srcdir)
    profile = _profile()
    full = load_results(root / "results", "full")
    _, current = build_results(root / "results", profile)  # at full: its own, unpublished runs
    return comparison_rows(current, full, kind), profile, current, full


def _num(x) -> str:
    """A signed number of three significant digits; an unbounded end as −∞ or +∞."""
    if x is None:
        return "—"
    if math.isinf(x):
        return "+∞" if x > 0 else "−∞"
    return f"{x:+.3g}".replace("-", "−")


def _size(x) -> str:
    """An unsigned size (δ, Δ, a half-width) of three significant digits."""
    return "—" if x is None else ("∞" if math.isinf(x) else f"{x:.3g}")


def _runs(c) -> str:
    """Runs per arm of a comparison: ``5``, or ``5 and 3`` for unpaired arms."""
    return str(c.n) if isinstance(c.n, int) else f"{c.n[0]} and {c.n[1]}"


def _fewest_runs(c) -> int:
    return c.n if isinstance(c.n, int) else min(c.n)


def _with_unit(text: str, unit: str | None) -> str:
    return f"{text} {unit}" if unit else text


def _interval(c, unit: str | None = None) -> str:
    """``effect [low, high] unit`` of a comparison."""
    return _with_unit(f"{_num(c.effect)} [{_num(c.low)}, {_num(c.high)}]", unit)


def _delta(row) -> float | None:
    """The row's δ (smallest effect that matters), else its primary comparison's."""
    if row.get("smallest_effect") is not None:
        return row["smallest_effect"]
    c = row.get("primary") or row.get("primary_full")
    return None if c is None else c.smallest_effect


def _thesis_delta(row) -> float | None:
    """The row's Δ (the thesis's own effect), else its primary comparison's."""
    if row.get("thesis_effect") is not None:
        return row["thesis_effect"]
    c = row.get("primary") or row.get("primary_full")
    return None if c is None else c.thesis_effect


def _is_comparative(row) -> bool:
    """A row of a comparison of two arms: it has a primary comparison (here or at full) or a δ."""
    return any(row.get(k) is not None for k in ("primary", "primary_full", "smallest_effect"))



def _has_full(row) -> bool:
    """Whether a row has full-profile results."""
    return row.get("primary_full") is not None or row.get("ours_full") not in (None, "", "—")
