"""Seeding and device choice, shared by every notebook."""

from __future__ import annotations

import random
import sys

import numpy as np

from .profiles import check_device


def seed_everything(seed: int) -> np.random.Generator:
    """Seed python's, numpy's and torch's generators from ``seed``.

    Torch is asked for deterministic algorithms (warning only where none exists), so the same
    parameters give the same numbers on the CPU. Returns a numpy ``Generator`` seeded with
    ``seed`` for code that takes one explicitly.

    The flag is set as ``torch.use_deterministic_algorithms`` sets it, without the import of
    ``torch._inductor.config`` that the public function makes to pass the flag on to
    ``torch.compile`` (which nothing here uses): that import took 6.6 s of a notebook's start here,
    more than torch itself. Where torch lacks the internal setter, the public function is called.
    """
    import torch

    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    setter = getattr(torch._C, "_set_deterministic_algorithms", None)
    if setter is None or "torch._inductor.config" in sys.modules:
        torch.use_deterministic_algorithms(True, warn_only=True)
    else:
        setter(True, warn_only=True)
    return np.random.default_rng(seed)


def choose_device(device: str = "auto") -> str:
    """``auto`` gives ``cuda`` when a GPU is visible, else ``cpu``; ``cuda`` without one is an error."""
    import torch

    check_device(device)
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise ValueError("device='cuda' was asked for but no CUDA device is visible; use 'auto' or 'cpu'")
    return device
