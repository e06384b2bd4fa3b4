"""Notebook 07's views: the sampler grouped by frame against one copy of the frame per box, and one
training step of every arm, side by side.

``thesislib.traffic.views.sample_cells`` calls ``grid_sample`` once per frame with that frame's
boxes stacked; the path it replaced indexed ``images[index]``, a copy of the whole 640 x 360 frame
for every box, before one ``grid_sample``. This script first checks that both give the same cells
(taps at most two pixels apart, so that the pyramid reads the frame itself and the old path is
comparable), then times both in turns and prints their medians and ratio; then it times one
training step (forward, backward, AdamW) of each arm's module on 4 frames of 10 boxes, one
thread, in turns. Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_views.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

from thesislib.traffic.poses import PoseRanges
from thesislib.traffic.view_distance import ViewDistanceModule
from thesislib.traffic.views import direction_pixels, normalised_directions, sample_cells, tap_levels, view_frames


def per_box_copy(images, index, pixels):
    """The replaced path: a copy of the frame per box, then one bilinear sample per tap."""
    h, w = images.shape[-2:]
    grid = np.stack([pixels[..., 0] / w * 2 - 1, pixels[..., 1] / h * 2 - 1], axis=-1)
    grid = torch.from_numpy(np.nan_to_num(grid, nan=-2.0).astype(np.float32))
    return F.grid_sample(images[torch.as_tensor(index)], grid, mode="bilinear", padding_mode="zeros",
                         align_corners=False)


def medians(functions: dict, repeats: int) -> dict:
    times = {name: [] for name in functions}
    for rep in range(repeats + 2):
        for name, f in functions.items():
            start = time.perf_counter()
            f()
            if rep >= 2:  # two warm-up rounds
                times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def main(repeats: int = 10):
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    cameras = [PoseRanges().camera(s, "seen") for s in range(4)]
    images = torch.rand(4, 3, 360, 640, generator=torch.Generator().manual_seed(0))
    k = 40
    index = np.repeat(np.arange(4), k // 4)
    x0, y0 = rng.uniform(50, 550, k), rng.uniform(50, 300, k)
    boxes = np.stack([x0, y0, x0 + rng.uniform(10, 60, k), y0 + rng.uniform(8, 40, k)], 1)

    frames, radius = np.empty((k, 3, 3)), np.empty(k)
    for i in range(4):
        rows = np.flatnonzero(index == i)
        frames[rows], radius[rows] = view_frames(cameras[i], boxes[rows])
    pixels = direction_pixels([cameras[i] for i in index], normalised_directions(frames, np.minimum(radius, 0.008), 16))
    assert tap_levels(pixels).max() == 0  # the frame itself: the old path read no pyramid
    new, old = sample_cells(images, index, pixels, 1), per_box_copy(images, index, pixels)
    assert torch.allclose(new, old, atol=1e-6), float((new - old).abs().max())
    t = medians({"grouped by frame": lambda: sample_cells(images, index, pixels, 1),
                 "a frame copy per box": lambda: per_box_copy(images, index, pixels)}, repeats)
    print(f"sampler, {k} boxes of 16 x 16 cells, one thread (the same cells up to 1e-6):")
    for name, s in t.items():
        print(f"  {name:22s} {1000 * s:7.2f} ms")
    print(f"  ratio {t['a frame copy per box'] / t['grouped by frame']:.1f}x")

    boxes_t = torch.as_tensor(boxes, dtype=torch.float32)
    pairs = torch.as_tensor(np.array([(i, i + 1) for i in range(0, k - 1, 2)]))
    steps = {}
    for name, view, size in (("rays only", "none", 16), ("planar", "planar", 16), ("normalised", "normalised", 16),
                             ("spherical, b = 8", "spherical", 16), ("spherical, b = 16", "spherical", 32),
                             ("whole frame (sphere)", "whole_frame", 16),
                             ("whole frame (planar)", "whole_frame_planar", 16)):
        model = ViewDistanceModule(view, crop_size=size)
        optimiser = torch.optim.AdamW(model.parameters(), 1e-3)

        def step(model=model, optimiser=optimiser):
            p_a, p_b, d = model(images, index, boxes_t, pairs, cameras=cameras)
            (d.sum() + p_a.sum() + p_b.sum()).backward()
            optimiser.step()
            optimiser.zero_grad()

        steps[name] = step
    t = medians(steps, repeats)
    print("one training step of each arm, 4 frames, 40 boxes, 20 pairs, one thread:")
    for name, s in t.items():
        print(f"  {name:22s} {1000 * s:7.1f} ms  ({s / t['planar']:.1f}x planar)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
