"""The GN's crop of a vertex map to an edge box (eqs 3.11-3.12, ``relations.pair_boxes.crop_to_box``)
two ways, side by side in one run: torch's ``grid_sample`` (bilinear, border padding, times the
inside mask: the definition, and the library's path until issue 46) against the library's two
batched matrix products (both grids are axis-aligned, so the reading is separable).

It measures, on one thread, in turns so that a slow moment falls on both:

1. forward plus backward of the crop alone, one batch of the book's size (4 scenes of 12 objects:
   528 ordered pairs, 16 channels, 14 x 14 crops), after checking that the two agree to float32
   rounding in values and gradients;
2. forward plus backward of one GN training batch (4 scenes of 12 objects on 256-channel 32 x 32
   maps, the book's width 16), the same batch with either crop.

Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_crop_to_box.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch

from thesislib.binpicking.relations import models
from thesislib.binpicking.relations.pair_boxes import crop_by_grid_sample, crop_to_box


def _boxes(gen: torch.Generator, n: int, image: float = 256.0) -> torch.Tensor:
    low = torch.rand(n, 2, generator=gen) * (image - 80)
    return torch.cat([low, low + 20 + torch.rand(n, 2, generator=gen) * 56], 1)


def _crop_inputs(seed: int = 0, pairs: int = 528, channels: int = 16, size: int = 14):
    gen = torch.Generator().manual_seed(seed)
    map_boxes = _boxes(gen, pairs)
    shift = (torch.rand(pairs, 2, generator=gen) - 0.5) * 40
    target_boxes = torch.cat([map_boxes[:, :2] + shift, map_boxes[:, :2] + shift + 10
                              + torch.rand(pairs, 2, generator=gen) * 40], 1)
    maps = torch.randn(pairs, channels, size, size, generator=gen, requires_grad=True)
    return maps, map_boxes, target_boxes


def _in_turns(paths: dict, step, repeats: int) -> dict:
    times = {name: [] for name in paths}
    for round_ in range(repeats + 2):
        for name in paths if round_ % 2 else list(paths)[::-1]:
            start = time.perf_counter()
            step(paths[name])
            if round_ >= 2:
                times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def _report(title: str, medians: dict, repeats: int) -> None:
    print(title)
    for name, t in medians.items():
        print(f"  {name:<28}{1e3 * t:>8.2f} ms (median of {repeats}, one thread)")
    slow, fast = medians.values()
    print(f"  ratio: {slow / fast:.2f}x")


def main(repeats: int = 30) -> dict:
    torch.set_num_threads(1)
    paths = {"grid_sample": crop_by_grid_sample, "two matrix products (library)": crop_to_box}
    maps, map_boxes, target_boxes = _crop_inputs()
    weights = torch.linspace(-1, 1, maps.numel()).reshape(maps.shape)
    values, grads = {}, {}
    for name, f in paths.items():
        y = f(maps, map_boxes, target_boxes)
        values[name] = y.detach()
        grads[name], = torch.autograd.grad((y * weights).sum(), maps)
    (a, b), (ga, gb) = values.values(), grads.values()
    print(f"largest difference: forward {float((a - b).abs().max()):.2e}, gradient {float((ga - gb).abs().max()):.2e} "
          f"(values of order {float(a.abs().max()):.1f})")

    def crop_step(f):
        maps.grad = None
        f(maps, map_boxes, target_boxes).sum().backward()

    crop = _in_turns(paths, crop_step, repeats)
    _report("crop, forward + backward, 528 pairs x 16 channels x 14 x 14:", crop, repeats)

    gen = torch.Generator().manual_seed(1)
    features = torch.randn(4, 256, 32, 32, generator=gen)
    boxes = [_boxes(gen, 12) for _ in range(4)]
    torch.manual_seed(0)
    model = models.GraphNetwork(in_channels=256, width=16)
    original = models.crop_to_box

    def gn_step(f):
        models.crop_to_box = f
        try:
            model.zero_grad()
            sum(lg.sum() for _, lg in model(features, boxes, 256)).backward()
        finally:
            models.crop_to_box = original

    pairs = sum(len(model.candidate_pairs(b, 256)) for b in boxes)
    gn = _in_turns(paths, gn_step, max(5, repeats // 3))
    _report(f"GN training batch, forward + backward, 4 scenes x 12 objects ({pairs} pairs), width 16:",
            gn, max(5, repeats // 3))
    return {"crop": crop, "gn": gn}


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30)
