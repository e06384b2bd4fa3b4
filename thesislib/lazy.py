"""Public names of a package that load on first use (PEP 562), so that importing a light part of
the package (its chapter object) does not import the heavy ones (torch, pybullet)."""

from __future__ import annotations

import importlib
from typing import Callable, Mapping


def exports(package: str, names: Mapping[str, str]) -> tuple[Callable, Callable]:
    """``__getattr__`` and ``__dir__`` for ``package``'s ``__init__``: ``names`` maps each public name
    to the relative module that defines it, imported when the name is first read."""
    module_globals = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        if name in names:
            value = getattr(importlib.import_module(names[name], package), name)
            module_globals[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted([*module_globals, *names])

    return __getattr__, __dir__
