"""A lone detector on one thread against two (notebook 03's ``detector_threads``), side by side.

At ``book`` notebook 03 trains one detector (the RGB-D one runs at ``full``): on one thread the
other core idles for ten minutes. This script times one training step of the ``book`` detector
(256 x 256 images, width 48, batches of 4, SGD) on 1 and on 2 threads, in turns (one step of each,
``repeats`` times, after two warm-up rounds), prints the medians and their ratio, and first checks
that both give the same loss up to float32's tolerance (their sums are taken in other orders, so
the numbers differ in the last bits: ``detector_threads`` is therefore part of the detector's
key). Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_detector_threads.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch

from bench_training_steps import detector_step


def main(repeats: int = 10) -> None:
    step = detector_step()
    losses = {}
    for n in (1, 2):
        torch.set_num_threads(n)
        torch.manual_seed(0)
        losses[n] = detector_step()()
    assert abs(losses[1] - losses[2]) <= 1e-4 * abs(losses[1]), losses
    times = {1: [], 2: []}
    for r in range(repeats + 2):
        for n in (1, 2):
            torch.set_num_threads(n)
            start = time.perf_counter()
            step()
            if r >= 2:
                times[n].append(time.perf_counter() - start)
    median = {n: float(np.median(t)) for n, t in times.items()}
    print(f"torch {torch.__version__}; the book detector's training step, medians of {repeats} taken in turns")
    print(f"  same loss on 1 and 2 threads: {losses[1]:.6f} and {losses[2]:.6f}")
    for n in (1, 2):
        print(f"  {n} thread(s): {1e3 * median[n]:7.1f} ms  (spread {1e3 * np.ptp(times[n]):.1f} ms)")
    print(f"  2 threads are {median[1] / median[2]:.2f}x as fast as 1")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
