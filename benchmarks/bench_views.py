"""Notebook 07's views and frames, each faster path against the one it replaced, side by side.

1. ``thesislib.traffic.views.sampling.sample_cells`` calls ``grid_sample`` once per frame with that frame's
   boxes stacked; the first path it replaced indexed ``images[index]``, a copy of the whole 640 x 360
   frame for every box, before one ``grid_sample`` (compared where the taps lie at most two pixels
   apart, so that the pyramid reads the frame itself and the old path is comparable).
2. The second path it replaced (:func:`every_level_per_call`) built each frame's pyramid on every
   call and sampled every tap at every level up to the frame's coarsest, keeping the right one with
   ``torch.where``; the runs now read each frame's pyramid from ``cached_pyramids`` (built once per
   data set and frame) and sample each tap at its own level only. Both give the same cells, bit
   for bit, which is checked for every view before they are timed.
3. One training step (forward, backward, AdamW) of each arm's module on 4 frames of 10 boxes, the
   pyramids cached as in the runs.
4. A frame of notebook 07's data with and without the renders of each vehicle alone that only its
   visible fraction needs (the same image and boxes, checked).

One thread, arms timed in turns, medians. Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_views.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

from thesislib.traffic.sim.poses import PoseRanges
from thesislib.traffic.views.modules import ViewDistanceModule
from thesislib.traffic.sim.scene import simulate_frame
from thesislib.traffic.views.sampling import (VIEWS, box_views, direction_pixels, frame_pyramid, normalised_directions,
                                              sample_cells, tap_levels, view_frames)


def per_box_copy(images, index, pixels):
    """The replaced path: a copy of the frame per box, then one bilinear sample per tap."""
    h, w = images.shape[-2:]
    grid = np.stack([pixels[..., 0] / w * 2 - 1, pixels[..., 1] / h * 2 - 1], axis=-1)
    grid = torch.from_numpy(np.nan_to_num(grid, nan=-2.0).astype(np.float32))
    return F.grid_sample(images[torch.as_tensor(index)], grid, mode="bilinear", padding_mode="zeros",
                         align_corners=False)


def every_level_per_call(images, image_index, pixels, taps):
    """The second replaced path: each frame's pyramid built on every call, every tap sampled at
    every level up to the frame's coarsest, the tap's own level kept with ``torch.where``."""
    h, w = images.shape[-2:]
    p = np.asarray(pixels, dtype=np.float64)
    grid = np.stack([p[..., 0] / w * 2 - 1, p[..., 1] / h * 2 - 1], axis=-1)
    grid = torch.from_numpy(np.nan_to_num(grid, nan=-2.0).astype(np.float32))
    levels = torch.as_tensor(tap_levels(p))
    index = np.asarray(image_index, dtype=np.int64)
    k, rows, cols = grid.shape[:3]
    samples = images.new_zeros((k, images.shape[1], rows, cols))
    for i in np.unique(index):
        mine = torch.as_tensor(np.flatnonzero(index == i))
        level_image = images[int(i)][None]
        for level in range(int(levels[mine].max()) + 1):
            if level:
                level_image = F.avg_pool2d(level_image, 2, ceil_mode=True)
            used = levels[mine] == level
            if not bool(used.any()):
                continue
            stacked = F.grid_sample(level_image, grid[mine].reshape(1, -1, cols, 2), mode="bilinear",
                                    padding_mode="zeros", align_corners=False)
            read = stacked[0].reshape(images.shape[1], len(mine), rows, cols).transpose(0, 1)
            samples[mine] = torch.where(used[:, None], read, samples[mine])
    return F.avg_pool2d(samples, taps) if taps > 1 else samples


def box_views_replaced(view, images, index, boxes, cameras, size=16):
    """``box_views`` through the replaced sampler (:func:`every_level_per_call`)."""
    import thesislib.traffic.views.sampling as views

    real = views.sample_cells
    views.sample_cells = lambda images, index, pixels, taps, *rest: every_level_per_call(images, index, pixels, taps)
    try:
        return views.box_views(view, images, index, boxes, cameras, size=size)
    finally:
        views.sample_cells = real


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
    levels = frame_pyramid(images)
    pyramids = [[images[i]] + [level[i] for level in levels] for i in range(4)]
    print("each view of the 40 boxes, 16 x 16 cells of 2 x 2 taps (the same cells, bit for bit):")
    for view in VIEWS:
        old = lambda view=view: box_views_replaced(view, images, index, boxes_t, cameras, size=16)
        new = lambda view=view: box_views(view, None, index, boxes_t, cameras, size=16, pyramids=pyramids)
        assert torch.equal(old(), new()), view
        t = medians({"old": old, "new": new}, repeats)
        print(f"  {view:10s} every level, pyramid per call {1000 * t['old']:6.2f} ms; own level, cached pyramid "
              f"{1000 * t['new']:6.2f} ms; ratio {t['old'] / t['new']:.1f}x")

    pairs = torch.as_tensor(np.array([(i, i + 1) for i in range(0, k - 1, 2)]))
    steps = {}
    for name, view, size in (("rays only", "none", 16), ("planar", "planar", 16), ("normalised", "normalised", 16),
                             ("spherical, b = 8", "spherical", 16), ("spherical, b = 16", "spherical", 32),
                             ("whole frame (sphere)", "whole_frame", 16),
                             ("whole frame (planar)", "whole_frame_planar", 16)):
        model = ViewDistanceModule(view, crop_size=size)
        optimiser = torch.optim.AdamW(model.parameters(), 1e-3)
        inputs = {} if view in ("none", "whole_frame_planar") else {"pyramids": pyramids}

        def step(model=model, optimiser=optimiser, inputs=inputs):
            p_a, p_b, d = model(images, index, boxes_t, pairs, cameras=cameras, **inputs)
            (d.sum() + p_a.sum() + p_b.sum()).backward()
            optimiser.step()
            optimiser.zero_grad()

        steps[name] = step
    t = medians(steps, repeats)
    print("one training step of each arm, 4 frames, 40 boxes, 20 pairs, one thread, pyramids cached:")
    for name, s in t.items():
        print(f"  {name:22s} {1000 * s:7.1f} ms  ({s / t['planar']:.1f}x planar)")

    ranges = PoseRanges()
    seeds = range(4 * 1_000_000, 4 * 1_000_000 + max(2, repeats // 3))
    with_fraction = [simulate_frame(s, camera=ranges.camera(s, "seen")) for s in seeds[:1]]
    without = [simulate_frame(s, camera=ranges.camera(s, "seen"), visible_fraction=False) for s in seeds[:1]]
    assert np.array_equal(with_fraction[0].rgb, without[0].rgb)
    times = {True: [], False: []}
    for s in seeds:
        for flag in (True, False):
            start = time.perf_counter()
            simulate_frame(s, camera=ranges.camera(s, "seen"), visible_fraction=flag)
            times[flag].append(time.perf_counter() - start)
    full, quick = np.median(times[True]), np.median(times[False])
    print(f"one frame of notebook 07's data ({len(seeds)} frames each way, the same image): with the visible "
          f"fraction {full:.3f} s, without {quick:.3f} s; ratio {full / quick:.2f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
