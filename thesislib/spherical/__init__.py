"""Spherical CNNs on the CPU (thesis Sections 2.4 and 4.4): grids of S² and SO(3), Fourier
transforms, S² and SO(3) convolutions, and the spherical-cap experiment of notebook 05."""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "quadrature_weights": ".grid", "rotation_zyz": ".grid", "s2_grid": ".grid", "so3_grid": ".grid",
    "S2Conv": ".layers", "SO3Conv": ".layers", "s2_analysis": ".transforms", "s2_synthesis": ".transforms",
    "so3_analysis": ".transforms", "so3_integrate": ".transforms", "so3_synthesis": ".transforms"
}
__all__ = ["quadrature_weights", "rotation_zyz", "s2_grid", "so3_grid", "S2Conv", "SO3Conv", "s2_analysis",
           "s2_synthesis", "so3_analysis", "so3_integrate", "so3_synthesis"]


# read on first use: the chapter object (chapters.py) loads without torch
__getattr__, __dir__ = exports(__name__, _LAZY)
