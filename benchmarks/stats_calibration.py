"""Calibration of ``thesislib.stats.compare`` on simulated data with run and item effects.

Prints, for 3, 5 and 10 runs per arm (30 items), how often each interval says "agrees" on null
data (nominal: 2.5 %) and how often it covers the true effect (nominal: 95 %), for the default
(two-way jackknife, t at the fewest degrees of freedom), Welch-Satterthwaite's degrees of freedom
and the two-way percentile bootstrap; then the power of the first two when the items dominate.
Run: ``.venv/bin/python benchmarks/stats_calibration.py [trials]`` (about a minute at 2000).
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_stats import hierarchical  # noqa: E402  (the simulator the tests use)

from thesislib.stats import compare  # noqa: E402

ARMS = {"jackknife, min dof (default)": {}, "jackknife, Satterthwaite dof": {"dof": "satterthwaite"},
        "percentile bootstrap": {"method": "bootstrap", "n_boot": 1000}}


def main(trials: int = 2000) -> None:
    print(f"{'runs':>4}  {'method':<30} {'null agrees':>11} {'coverage':>9}")
    for runs in (3, 5, 10):
        for name, options in ARMS.items():
            rng = np.random.default_rng(1000 + runs)  # the same data for every method
            n = trials if "bootstrap" not in name else max(100, trials // 5)
            agrees = covers = 0
            for t in range(n):
                agrees += compare(*hierarchical(rng, runs, 30), seed=t, **options).verdict == "agrees"
                c = compare(*hierarchical(rng, runs, 30, effect=0.7), seed=t, **options)
                covers += c.low <= 0.7 <= c.high
            print(f"{runs:>4}  {name:<30} {100 * agrees / n:>10.1f}% {100 * covers / n:>8.1f}%  ({n} trials)")
    print("\npower when the runs hardly differ and the items vary (effect 0.3, 100 items, 300 trials):")
    for runs in (3, 5):
        for name, options in list(ARMS.items())[:2]:
            rng = np.random.default_rng(5)
            wins = sum(compare(*hierarchical(rng, runs, 100, effect=0.3, run_sd=0.02, item_sd=1.0, noise_sd=0.2),
                               **options).verdict == "agrees" for _ in range(300))
            print(f"{runs:>4}  {name:<30} {100 * wins / 300:>10.1f}%")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
