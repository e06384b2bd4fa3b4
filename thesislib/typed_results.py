"""Typed views of a results file's metrics below their top level, for the schemas of the chapter
objects (``Field(..., parse=...)``): the claims read them through attributes
(``m.end_to_end["bin"].pred_box_f1``), and ``Chapter.check_metrics`` parses every field when a
results file is checked (``make test`` checks each smoke results file), so a key that a notebook
renames or drops fails there, naming itself, not at the book's build.

- :class:`Record`: a small frozen dataclass with ``from_dict`` / ``as_dict``, as
  :class:`thesislib.stats.Comparison` has; ``from_dict`` refuses a missing or an unknown key.
- :func:`mapping`: ``{key: value}`` with each value parsed (per family, per model, per arm...).
- :func:`comparisons`: a field that holds stored comparisons, at any depth, beside other values:
  each comparison reads back as a :class:`~thesislib.stats.Comparison` when it is read, and only
  then, so that :func:`thesislib.results.mark_primary` still finds the one comparison a claim reads.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, Callable

from .stats import Comparison

# the keys every stored comparison has (Comparison.from_dict reads δ, Δ, the degrees of freedom and the
# variances as None where a file written before they were recorded lacks them); a file may add others
COMPARISON_KEYS = frozenset(("effect", "low", "high", "n", "items", "verdict", "method", "confidence"))


def field(parse: Callable[[Any], Any]) -> Any:
    """A :class:`Record` field whose stored value is read through ``parse``."""
    return dataclasses.field(metadata={"parse": parse})


class Record:
    """Base of a frozen dataclass of a results file: :meth:`from_dict` reads one stored dict (each
    field through its ``parse``, :func:`field`), refusing missing and unknown keys."""

    @classmethod
    def from_dict(cls, d: Any):
        if not isinstance(d, Mapping):
            raise TypeError(f"{cls.__name__} is stored as a dict, got {type(d).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        missing, unknown = [n for n in names if n not in d], sorted(set(d) - set(names))
        if missing or unknown:
            raise KeyError(f"{cls.__name__}: " + "; ".join(
                part for part in (f"missing {missing}" if missing else "", f"unknown {unknown}" if unknown else "")
                if part))
        return cls(**{f.name: f.metadata.get("parse", _same)(d[f.name]) for f in dataclasses.fields(cls)})

    def as_dict(self) -> dict:
        return {f.name: _stored(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _same(value: Any) -> Any:
    return value


def _stored(value: Any) -> Any:
    if isinstance(value, (Record, Comparison)):
        return value.as_dict()
    if isinstance(value, StoredComparisons):
        return value.stored
    if isinstance(value, Mapping):
        return {k: _stored(v) for k, v in value.items()}
    return value


def mapping(parse: Callable[[Any], Any] = _same) -> Callable[[Any], dict]:
    """``{key: parse(value)}`` of a stored dict."""
    def read(d: Any) -> dict:
        if not isinstance(d, Mapping):
            raise TypeError(f"expected a dict of entries, got {type(d).__name__}")
        return {k: parse(v) for k, v in d.items()}
    return read


def number(value: Any) -> float | None:
    """A stored number (``None``: undefined, as a results file writes NaN and infinities)."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise TypeError(f"expected a number, got {value!r}")
    return None if value is None else float(value)


def numbers(value: Any) -> list[float | None]:
    """A stored list of numbers (one per run, per level...)."""
    if not isinstance(value, list):
        raise TypeError(f"expected a list of numbers, got {type(value).__name__}")
    return [number(v) for v in value]


def is_comparison(value: Any) -> bool:
    """Whether a stored value is a comparison (it holds every key of :data:`COMPARISON_KEYS`)."""
    return isinstance(value, Mapping) and COMPARISON_KEYS <= set(value.keys())


class StoredComparisons(Mapping):
    """A stored dict whose comparisons (at any depth) read back as
    :class:`~thesislib.stats.Comparison` when they are read, other values as they are (nested dicts
    as views of their own). Built, it has checked every dict that carries a ``verdict``: each must
    be a whole comparison. ``extra(key, name)`` reads a value stored beside a comparison's own
    (such as notebook 09's ``question``)."""

    def __init__(self, stored: Mapping, path: str = ""):
        self.stored, self._path = stored, path
        for key, value in stored.items():
            if isinstance(value, Mapping) and "verdict" in value.keys() and not is_comparison(value):
                raise KeyError(f"comparison {path}{key!r} lacks {sorted(COMPARISON_KEYS - set(value.keys()))}")
            if isinstance(value, Mapping) and not is_comparison(value):
                StoredComparisons(value, f"{path}{key!r}/")

    def __getitem__(self, key):
        value = self.stored[key]
        if is_comparison(value):
            return Comparison.from_dict(value)
        return StoredComparisons(value, f"{self._path}{key!r}/") if isinstance(value, Mapping) else value

    def __iter__(self):
        return iter(self.stored)

    def __len__(self) -> int:
        return len(self.stored)

    def extra(self, key, name: str, default: Any = None) -> Any:
        return dict.get(self.stored[key], name, default) if isinstance(self.stored[key], dict) else default


def comparisons(value: Any) -> StoredComparisons:
    """The parse of a field that holds comparisons (:class:`StoredComparisons`)."""
    if not isinstance(value, Mapping):
        raise TypeError(f"expected a dict of comparisons, got {type(value).__name__}")
    return StoredComparisons(value)

