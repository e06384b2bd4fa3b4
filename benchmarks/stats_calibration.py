"""Calibration of ``thesislib.stats.compare`` on simulated data with run and item effects, and with
seeds that misbehave.

Prints, for 3, 5 and 10 runs per arm (30 items), how often each interval says "agrees" on null
data (nominal: 2.5 %) and how often it covers the true effect (nominal: 95 %), for the default
(two-way jackknife, t at the fewest degrees of freedom), Welch-Satterthwaite's degrees of freedom
and the two-way percentile bootstrap; then the power of the first two when the items dominate.

Then, at 3 and 5 runs, the default's false "differs" (H < 0) and false "agrees" (L > 0) on null data
(nominal: 2.5 % each) beside those of the normal seeds above:

- **skewed seeds**: each seed's paired difference has a right-skewed effect, ``exponential − 1``
  scaled to the run spread of the normal case (standard deviation ``√2 · run_sd``: one arm's seed
  effect skewed, the other's 0), with the same items and noise as the normal case; and the same
  with the seeds alone (per-run scores, no items), where nothing else widens the interval;
- **one seed in five fails**: each seed of the arm expected to be worse fails with probability 1/5
  (a diverged training), its score then a large outlier (10 run standard deviations worse), with
  the share of comparisons holding a failed seed and the share of those that
  :func:`thesislib.stats.failed_runs` flags against a trivial floor.

Last, the smallest one-sided p-value that the exact sign-flip test over seeds
(:func:`thesislib.stats.sign_flip_p`) can reach at 5 and 6 seeds: ``2^-n``, 1/32 = 3.1 % at 5 seeds,
above the interval's one-sided 2.5 %, which is why no distribution-free test over 5 seeds can
exclude 0 there, and why :func:`thesislib.stats.seeds_agree` starts at 6.

Run: ``.venv/bin/python benchmarks/stats_calibration.py [--quick | --full] [trials]``; ``--quick``
(the default, about a minute) takes 1000 trials per row of the first table and 2000 per row of the
misbehaving seeds, ``--full`` 4000 and 10000; ``trials`` overrides the first table's.
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_stats import hierarchical  # noqa: E402  (the simulator the tests use)

from thesislib.stats import compare, failed_runs, sign_flip_p  # noqa: E402

ARMS = {"jackknife, min dof (default)": {}, "jackknife, Satterthwaite dof": {"dof": "satterthwaite"},
        "percentile bootstrap": {"method": "bootstrap", "n_boot": 1000}}
SIZES = {"--quick": (1000, 2000), "--full": (4000, 10_000)}
RUN_SD = 1.0  # hierarchical()'s default run spread of each arm
FAILURE_RATE, FAILURE_SIZE = 0.2, 10.0


def calibration(trials: int) -> None:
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


def _normal(rng, runs):
    return (*hierarchical(rng, runs, 30), None)


def _skewed(rng, runs):
    a, b = hierarchical(rng, runs, 30, run_sd=0.0)
    return a + np.sqrt(2) * RUN_SD * (rng.exponential(1.0, (runs, 1)) - 1), b, None


def _skewed_seeds_alone(rng, runs):
    return np.sqrt(2) * RUN_SD * (rng.exponential(1.0, runs) - 1), np.zeros(runs), None


def _one_in_five_fails(rng, runs):
    """Null arms, and which seeds of the worse one failed (their scores 10 run sds lower)."""
    a, b = hierarchical(rng, runs, 30)
    failed = rng.random(runs) < FAILURE_RATE
    return a, b - FAILURE_SIZE * RUN_SD * failed[:, None], failed


NULLS = {"normal seeds (as above)": _normal, "skewed seeds (exp - 1)": _skewed,
         "skewed seeds alone, no items": _skewed_seeds_alone, "one seed in five fails": _one_in_five_fails}


def misbehaving(trials: int) -> None:
    print(f"\nnull data with seeds that misbehave (30 items, {trials} trials per row; nominal 2.5 % each):")
    print(f"{'runs':>4}  {'seeds':<30} {'false differs':>13} {'false agrees':>13}")
    for runs in (3, 5):
        for name, null in NULLS.items():
            rng = np.random.default_rng(2000 + runs)
            differs = agrees = holding = flagged = 0
            for _ in range(trials):
                a, b, failed = null(rng, runs)
                said = compare(a, b).verdict
                differs += said == "differs"
                agrees += said == "agrees"
                if failed is not None and failed.any():  # a trivial predictor's score: 5 run sds below the healthy
                    holding += 1
                    flagged += set(failed_runs(b.mean(1), trivial=-5 * RUN_SD)) == set(np.flatnonzero(failed))
            extra = (f"  ({100 * holding / trials:.0f} % hold a failed seed; failed_runs flags exactly those in "
                     f"{100 * flagged / max(holding, 1):.0f} % of them)") if null is _one_in_five_fails else ""
            print(f"{runs:>4}  {name:<30} {100 * differs / trials:>12.1f}% {100 * agrees / trials:>12.1f}%{extra}")


def sign_flip_floor() -> None:
    print("\nthe exact sign-flip test over seeds (thesislib.stats.sign_flip_p): its smallest one-sided p is 2^-n")
    for seeds in (5, 6):
        p = sign_flip_p(np.ones(seeds))
        verdict = "cannot reach" if p > 0.025 else "can reach"
        print(f"{seeds:>4} seeds: 1/{2 ** seeds} = {100 * p:.2f} %, which {verdict} the interval's one-sided 2.5 %")
    print("      so no distribution-free test over 5 seeds can exclude 0 at 2.5 %; seeds_agree starts at 6")


def main(argv: list[str]) -> None:
    sizes = SIZES["--full" if "--full" in argv else "--quick"]
    numbers = [a for a in argv if not a.startswith("--")]
    unknown = [a for a in argv if a.startswith("--") and a not in SIZES]
    if unknown or len(numbers) > 1:
        raise SystemExit(f"usage: stats_calibration.py [--quick | --full] [trials]; got {' '.join(argv)}")
    calibration(int(numbers[0]) if numbers else sizes[0])
    misbehaving(sizes[1])
    sign_flip_floor()


if __name__ == "__main__":
    main(sys.argv[1:])
