"""PyBullet, imported once without the build-time banner that it prints on the C level (to
standard error, which the book shows as a cell's output: every notebook that simulates opened with
it). Modules that simulate import ``pybullet`` from here; anything else pybullet writes stays
visible."""

from __future__ import annotations

import os
import sys


def _quiet_import():
    """``import pybullet`` with the process's standard error sent to the null device meanwhile."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)
    return pybullet


pybullet = _quiet_import()
