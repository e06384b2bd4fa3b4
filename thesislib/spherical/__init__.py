"""Spherical CNNs on the CPU (thesis Sections 2.4 and 4.4): grids of S² and SO(3), Fourier
transforms, S² and SO(3) convolutions, and the spherical-cap experiment of notebook 05. Its public
names load on first use.

- :mod:`thesislib.spherical.caps` -- The thesis's synthetic task of Section 4.4: images of one
  spherical cap on the S² grid, whose curved diameter is to be estimated;
- :mod:`thesislib.spherical.chapters` -- The chapter object of notebook 05 (spherical against planar
  convolutions on caps, Section 4.4);
- :mod:`thesislib.spherical.dense` -- A straightforward reference implementation of the S² and SO(3)
  convolutions: every azimuthal sum is a product with a dense matrix of complex exponentials instead
  of an FFT, on the same padded spectra, complex tables included (it is not e3nn's method, which
  ``benchmarks/e3nn_network.py`` builds). It computes the same function as
  :mod:`thesislib.spherical.layers` (a test checks it) and is the baseline of
  ``benchmarks/bench_spherical.py``;
- :mod:`thesislib.spherical.grid` -- Sampling grids of the sphere S² and of the rotation group
  SO(3), their quadrature weights, and the rotations they stand for (Cohen et al.'s spherical CNNs,
  thesis Sections 2.4 and 4.4);
- :mod:`thesislib.spherical.layers` -- S² and SO(3) convolutions (the thesis's equations (2.2) and
  (2.3), after Cohen et al.), computed spectrally with :mod:`thesislib.spherical.transforms`;
- :mod:`thesislib.spherical.rpn` -- The region-proposal network with bounding circles of the
  thesis's Figure 4.7, in a planar and a spherical version that differ only in their two
  convolutions;
- :mod:`thesislib.spherical.report` -- What notebook 05 reports from its runs: the error curves, the
  errors at the budget, the c chosen on validation, spherical against planar through
  :mod:`thesislib.stats`;
- :mod:`thesislib.spherical.summaries` -- The closing summary of notebook 05, computed from its
  metrics alone, worded from the verdicts (:func:`thesislib.claims.in_words`);
  ``tests/test_summaries.py`` feeds it inconclusive comparisons;
- :mod:`thesislib.spherical.transforms` -- Fourier transforms on S² and SO(3) on the grids of
  :mod:`thesislib.spherical.grid`, on torch;
- :mod:`thesislib.spherical.wigner` -- Wigner's small d matrices, computed in float64.
"""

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
