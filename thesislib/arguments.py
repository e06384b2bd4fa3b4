"""Checks of arguments that every module shares: one wording of the error, naming the parameter and
what is allowed, raised before any work starts.

``integer("seed", seed, low=0)`` returns ``seed`` as an ``int`` or raises ``ValueError("seed must be
a non-negative integer, got 1.5")``; ``number("lr", lr, low=0, open_low=True)`` returns a finite
``float`` or says "lr must be a positive number, got ...". Booleans are refused where numbers are
asked for (``True`` is an ``int`` to Python, never a count to a user).
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any


def _bounds(kind: str, low, high, open_low: bool, open_high: bool) -> str:
    if low == 0 and high is None:
        return f"a positive {kind}" if open_low else f"a non-negative {kind}"
    if low == 1 and high is None and kind == "integer":
        return "a positive integer"
    article = "an" if kind == "integer" else "a"
    if low is not None and high is not None:
        return f"{article} {kind} in {'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"
    if low is not None:
        return f"{article} {kind} {'>' if open_low else '>='} {low:g}"
    if high is not None:
        return f"{article} {kind} {'<' if open_high else '<='} {high:g}"
    return f"{article} {kind}"


def _fail(name: str, value: Any, allowed: str, optional: bool, unit: str):
    raise ValueError(f"{name} must be {'None or ' if optional else ''}{allowed}{' ' + unit if unit else ''}, got {value!r}")


def integer(name: str, value: Any, low: int | None = None, high: int | None = None, *, optional: bool = False,
            unit: str = "") -> int | None:
    """``value`` as an ``int`` when it is an integer (not a bool) in ``[low, high]``; ``None`` passes
    when ``optional``. ``unit`` ends the message ("pixels", "(middle GN blocks)")."""
    if value is None and optional:
        return None
    ok = isinstance(value, Integral) and not isinstance(value, bool)
    if not ok or (low is not None and value < low) or (high is not None and value > high):
        _fail(name, value, _bounds("integer", low, high, False, False), optional, unit)
    return int(value)


def number(name: str, value: Any, low: float | None = None, high: float | None = None, *, open_low: bool = False,
           open_high: bool = False, optional: bool = False, unit: str = "") -> float | None:
    """``value`` as a finite ``float`` (not a bool) within the bounds, closed unless ``open_low`` /
    ``open_high``; ``None`` passes when ``optional``."""
    if value is None and optional:
        return None
    ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if open_low else value >= low
    if ok and high is not None:
        ok = value < high if open_high else value <= high
    if not ok:
        _fail(name, value, _bounds("number", low, high, open_low, open_high), optional, unit)
    return float(value)


def number_list(name: str, text: Any, low: float, high: float) -> tuple[float, ...]:
    """Distinct numbers in ``(low, high)`` written ``"2e-3,4e-3"`` (a parameter given as text), as a
    tuple of floats; anything else raises a ``ValueError`` naming ``name``."""
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        values = ()
    if not values or not all(math.isfinite(v) and low < v < high for v in values) or len(set(values)) != len(values):
        raise ValueError(f"{name} must be distinct numbers in ({low:g}, {high:g}) separated by commas, got {text!r}")
    return values


# --------------------------------------------------------------------------- lists of values in one string

def names_ok(text: str, allowed: tuple[str, ...]) -> bool:
    """Whether ``text`` is distinct values of ``allowed`` separated by commas."""
    names = str(text).split(",")
    return bool(names) and len(set(names)) == len(names) and all(v in allowed for v in names)


def parse_counts(text: str) -> list[int]:
    """``"2,4,8"`` → ``[2, 4, 8]``; ``ValueError`` unless integers separated by commas."""
    try:
        return [int(v) for v in str(text).split(",")]
    except ValueError:
        raise ValueError(f"expected integers separated by commas, got {text!r}") from None


def counts_ok(text: str, low: int, high: int) -> bool:
    """Whether ``text`` is integers in ``[low, high]`` separated by commas."""
    try:
        values = parse_counts(text)
    except ValueError:
        return False
    return bool(values) and all(low <= v <= high for v in values)
