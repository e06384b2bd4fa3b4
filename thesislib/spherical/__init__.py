"""Spherical CNNs on the CPU (thesis Sections 2.4 and 4.4): grids of S² and SO(3), Fourier
transforms, S² and SO(3) convolutions, and the spherical-cap experiment of notebook 05."""

from .grid import quadrature_weights, rotation_zyz, s2_grid, so3_grid
from .layers import S2Conv, SO3Conv
from .transforms import s2_analysis, s2_synthesis, so3_analysis, so3_integrate, so3_synthesis

__all__ = ["quadrature_weights", "rotation_zyz", "s2_grid", "so3_grid", "S2Conv", "SO3Conv", "s2_analysis",
           "s2_synthesis", "so3_analysis", "so3_integrate", "so3_synthesis"]
