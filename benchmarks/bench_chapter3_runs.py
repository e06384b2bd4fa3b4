"""What one training run of notebook 03 costs, before and after the three cuts of issue 18.

1. **RoI align by grid_sample** (``thesislib.binpicking.detection.roi_align``) against torchvision's
   ``roi_align`` (same numbers, see ``tests/test_roi_align.py``): one training step of the
   detector and of both relationship modules, each with either crop, timed in turns.
2. **bfloat16 autocast** of the detector's forward pass (``detector_precision``): one step in
   float32 and in bfloat16, in turns.
3. **Two single-threaded processes instead of one process on two threads** (``thesislib.parallel``):
   ``steps`` steps in one process with two threads, then the same steps split over two forked
   processes with one thread each; the ratio of the two wall times is the gain in throughput.

Run alone, with nothing else on the machine: ``.venv/bin/python benchmarks/bench_chapter3_runs.py [repeats]``.
"""

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
import torch
from torchvision.ops import MultiScaleRoIAlign, roi_align

import thesislib.binpicking.relations.models as relation_models
from bench_training_steps import detector_step, relation_step, timed_in_turns

ORIGINAL_CROP = relation_models.roi_align_single


def torchvision_crop(features, rois, size, scale, aligned=False):
    return roi_align(features, rois, size, scale, 1, aligned=aligned)


def with_crop(make, crop):
    """A step function whose relationship module crops with ``crop`` (patched while it runs)."""
    step = make()

    def run():
        relation_models.roi_align_single = crop
        try:
            step()
        finally:
            relation_models.roi_align_single = ORIGINAL_CROP
    return run


def bf16(step):
    def run():
        with torch.autocast("cpu", dtype=torch.bfloat16):
            step()
    return run


def in_turns(steps: dict, repeats: int) -> dict:
    return {name: float(np.median(t)) for name, t in timed_in_turns(steps, repeats).items()}


_STEP = None
_BARRIER = None


def _worker(count: int) -> tuple[float, float]:
    torch.set_num_threads(1)
    for _ in range(2):
        _STEP()
    _BARRIER.wait()  # both start timing together, after their warm-up
    start = time.perf_counter()  # CLOCK_MONOTONIC: one clock for every process on Linux
    for _ in range(count):
        _STEP()
    return start, time.perf_counter()


def throughput_ratio(make, steps: int) -> tuple[float, float]:
    """Wall seconds of ``steps`` steps in one two-thread process, and of the same steps split over two
    one-thread processes (forked, the step built before the fork; each warms up with two steps, then
    both start at a barrier, and the time runs from the first start to the last end)."""
    global _STEP, _BARRIER
    _STEP = make()
    torch.set_num_threads(2)
    for _ in range(2):
        _STEP()
    start = time.perf_counter()
    for _ in range(steps):
        _STEP()
    one = time.perf_counter() - start
    context = get_context("fork")
    _BARRIER = context.Barrier(2)
    with ProcessPoolExecutor(2, mp_context=context) as pool:
        spans = list(pool.map(_worker, [steps // 2, steps - steps // 2]))
    return one, max(end for _, end in spans) - min(begin for begin, _ in spans)


def main(repeats: int = 8) -> None:
    torch.set_num_threads(2)
    print(f"torch {torch.__version__}; medians of {repeats} steps taken in turns, 2 threads")
    detector = in_turns({"torchvision roi_align, fp32": detector_step(MultiScaleRoIAlign(["0"], 7, sampling_ratio=1)), "grid_sample crop, fp32": detector_step(),
                         "grid_sample crop, bf16": bf16(detector_step())}, repeats)
    print("\n1-2. detector step (batch 4, 256 x 256, width 48)")
    base = detector["torchvision roi_align, fp32"]
    for name, t in detector.items():
        print(f"  {name:<32}{1e3 * t:8.1f} ms   {base / t:5.2f}x")
    print("\n1. relationship steps (4 scenes of 12 objects, width 16)")
    for kind in ("gn", "baseline"):
        t = in_turns({"torchvision": with_crop(lambda: relation_step(kind), torchvision_crop),
                      "grid_sample": relation_step(kind)}, repeats)
        print(f"  {kind:<10} torchvision {1e3 * t['torchvision']:6.1f} ms, grid_sample {1e3 * t['grid_sample']:6.1f} ms, "
              f"{t['torchvision'] / t['grid_sample']:5.2f}x")
    print("\n3. one process on 2 threads against 2 processes on 1 thread each (the same steps)")
    for name, make, steps in (("detector, bf16", lambda: bf16(detector_step()), 24),
                              ("GN", lambda: relation_step("gn"), 40), ("baseline", lambda: relation_step("baseline"), 60)):
        one, two = throughput_ratio(make, steps)
        print(f"  {name:<16}{steps} steps: {one:6.2f} s in one process, {two:6.2f} s in two, {one / two:5.2f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)
