"""Notebook 04's Nelder-Mead search for the smallest change of d_P under a forbidden motion
(:func:`thesislib.projection.checks.search_smallest_change`, most of ``check_combined``'s time),
timed side by side against the evaluation it replaced, which recomputed the pairs' ``d_P(x, y)``
and the half-turn about ``ĵ`` at every one of the search's evaluations.

Both arms run the same searches (the same starts, sizes and point pairs) in turns, and must find
bit for bit the same minima. Run alone, with nothing else on the machine:
``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_projection_search.py [repeats]``.
"""

import sys
import time

import numpy as np
from scipy.optimize import minimize

from thesislib.projection import I_HAT, projected_distance, rotation_matrix
from thesislib.projection.checks import SEARCH_SIZES, random_points, search_smallest_change


def old_search(rng, x, y, size: float, flip: bool, n_starts: int) -> float:
    """The search as it was: every evaluation computes ``d_P(x, y)`` and the half-turn again."""
    def motion(p):
        v = size * p[:5] / max(float(np.linalg.norm(p[:5])), 1e-300)
        R = rotation_matrix([0.0, v[3], v[4]])
        if flip:
            R = R @ rotation_matrix([0.0, np.pi, 0.0])
        return R @ rotation_matrix(p[5] * I_HAT), v[:3]

    def worst(p):
        R, t = motion(p)
        before = projected_distance(x, y)
        return float(np.max(np.abs(projected_distance(x @ R.T + t, y @ R.T + t) - before) / before))

    best = np.inf
    for _ in range(n_starts):
        result = minimize(worst, rng.normal(size=6), method="Nelder-Mead",
                          options={"maxiter": 1000, "xatol": 1e-10, "fatol": 1e-15})
        best = min(best, float(result.fun))
    return best


def main(repeats: int = 3) -> None:
    points = np.random.default_rng(0)
    x, y = random_points(points, 200), random_points(points, 200)
    arms = {"before (recomputed)": old_search, "now": search_smallest_change}
    times = {name: [] for name in arms}
    minima = {name: [] for name in arms}
    for _ in range(repeats):
        for name, search in arms.items():
            start = time.perf_counter()
            minima[name].append([search(np.random.default_rng(1), x, y, size, flip, 2)
                                 for size in SEARCH_SIZES for flip in (False, True)])
            times[name].append(time.perf_counter() - start)
    if minima["before (recomputed)"] != minima["now"]:
        raise SystemExit("the two searches found different minima")
    print(f"the same minima bit for bit ({len(SEARCH_SIZES) * 2} searches of 2 starts, 200 pairs); median of {repeats}:")
    for name, t in times.items():
        print(f"{name:<22}{np.median(t):8.2f} s")
    print(f"ratio {np.median(times['before (recomputed)']) / np.median(times['now']):.2f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
