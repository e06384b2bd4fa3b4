"""The claims' rows of this build (:func:`thesislib.claims.comparison_rows`) and their numbers as
the page's blocks and the forest plot write them: signed effects, sizes, runs per arm, intervals, δ
and Δ, and each row's readings (this build's profile and the committed full run's, each with its
role: *development* at ``book``, *confirmatory* at ``full``)."""

from __future__ import annotations

import math
from pathlib import Path

from .executed import _profile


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


# What each profile's runs are for: the book's are those the analysis was developed on; only the
# full runs, committed under results/full/, confirm
ROLES = {"smoke": "smoke test", "book": "development", "full": "confirmatory"}
FULL = "full"


def _role(profile: str | None) -> str:
    """``development`` (book), ``confirmatory`` (full), ``smoke test`` (smoke), else the profile
    (``this build`` when none is given)."""
    return ROLES.get(profile, profile) if profile else "this build"


def _build_role(profile: str | None) -> str:
    """The role of this build's reading, in a word or two: at full, this build's own (unpublished)
    runs, which are not the committed confirmatory ones."""
    return "this build (unpublished)" if profile == FULL else _role(profile)


def _build_label(profile: str | None) -> str:
    """This build's reading: ``development (book profile)``; at full, this build's own (unpublished)
    runs, which are not the committed confirmatory ones."""
    if profile == FULL:
        return "this build's full runs (unpublished)"
    return f"{_role(profile)} ({profile} profile)" if profile else "this build"


FULL_LABEL = "confirmatory (full profile)"


def _readings(row, profile: str | None = None) -> list[tuple[str, str, object]]:
    """The row's primary comparisons as ``(which, label, comparison)``, this build's first
    (``which`` = ``"build"``) then the committed full run's (``"full"``); only those that exist."""
    out = []
    if row.get("primary") is not None:
        out.append(("build", _build_label(profile), row["primary"]))
    if row.get("primary_full") is not None:
        out.append(("full", FULL_LABEL, row["primary_full"]))
    return out


def _decisive(row):
    """The comparison that gives a row's verdict: the committed full run's where there is one."""
    return row.get("primary_full") if row.get("primary_full") is not None else row.get("primary")


def _primary_label(row) -> str:
    """What the primary comparison compares (the claim's ``primary_label``): the row's own, else its claim's."""
    if row.get("primary_label") is not None:
        return row["primary_label"]
    return _primary_labels().get(row.get("key"), "")


_LABELS: dict[str, str] = {}


def _primary_labels() -> dict[str, str]:
    if not _LABELS:
        from thesislib.claims import all_claims

        _LABELS.update({c.key: c.primary_label for c in all_claims()})
    return _LABELS
