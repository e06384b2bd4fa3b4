"""The GN's crop of a vertex map to an edge box (eqs 3.11-3.12, ``relations.pair_boxes.crop_to_box``)
two ways, side by side in one run: torch's ``grid_sample`` (the library's path) against the same
bilinear reading written as two matrix products, since both grids are axis-aligned (the reading
is separable: a row's weights depend only on its y, a column's only on its x).

It measures forward plus backward of one batch of the book's size (4 scenes of 12 objects: 528
ordered pairs, 16 channels, 14 x 14 crops), one thread, and checks that the two paths agree to
float32 rounding. It changes no model: it tells what replacing ``grid_sample`` would buy one GN
training step (which issue 30 asks about), before anyone retrains the book's runs on it.
Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_crop_to_box.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch

from thesislib.binpicking.relations.pair_boxes import box_grid, crop_to_box


def _weights(coords: torch.Tensor, low: torch.Tensor, high: torch.Tensor, size: int) -> torch.Tensor:
    """``(N, T, S)`` linear-interpolation weights of the ``T`` points ``coords`` (``(N, T)``) on the
    ``S`` cell centres of the intervals ``[low, high]``, clamped to the outer centres (grid_sample's
    border padding, align_corners=False), zero for a point outside the interval."""
    u = (coords - low[:, None]) / (high - low).clamp_min(1e-6)[:, None] * size - 0.5  # in cell units
    u = u.clamp(0, size - 1)
    left = u.floor().clamp(max=size - 2) if size > 1 else torch.zeros_like(u)
    frac = u - left
    cells = torch.arange(size, dtype=coords.dtype)
    w = (cells == left[..., None]) * (1 - frac[..., None]) + (cells == left[..., None] + 1) * frac[..., None]
    inside = (coords >= low[:, None]) & (coords <= high[:, None])
    return w * inside[..., None].to(coords.dtype)


def crop_by_products(maps: torch.Tensor, map_boxes: torch.Tensor, target_boxes: torch.Tensor) -> torch.Tensor:
    """:func:`crop_to_box` as ``Wy @ map @ Wx^T`` per box."""
    size = maps.shape[-1]
    points = box_grid(target_boxes, size)
    xs, ys = points[:, 0, :, 0], points[:, :, 0, 1]  # (N, size) each: the grid is separable
    wx = _weights(xs, map_boxes[:, 0], map_boxes[:, 2], size)
    wy = _weights(ys, map_boxes[:, 1], map_boxes[:, 3], size)
    return torch.einsum("niu,ncuv,njv->ncij", wy, maps, wx)


def _inputs(seed: int = 0, pairs: int = 528, channels: int = 16, size: int = 14):
    gen = torch.Generator().manual_seed(seed)
    low = torch.rand(pairs, 2, generator=gen) * 180
    map_boxes = torch.cat([low, low + 20 + torch.rand(pairs, 2, generator=gen) * 56], 1)
    shift = (torch.rand(pairs, 2, generator=gen) - 0.5) * 40
    target_boxes = torch.cat([low + shift, low + shift + 10 + torch.rand(pairs, 2, generator=gen) * 40], 1)
    maps = torch.randn(pairs, channels, size, size, generator=gen, requires_grad=True)
    return maps, map_boxes, target_boxes


def main(repeats: int = 30) -> dict:
    torch.set_num_threads(1)
    maps, map_boxes, target_boxes = _inputs()
    paths = {"grid_sample (today)": crop_to_box, "two matrix products": crop_by_products}
    out = {name: f(maps, map_boxes, target_boxes) for name, f in paths.items()}
    grads = {}
    for name, y in out.items():
        maps.grad = None
        (y * torch.linspace(-1, 1, y.numel()).reshape(y.shape)).sum().backward()
        grads[name] = maps.grad.clone()
    a, b = (y.detach() for y in out.values())
    ga, gb = grads.values()
    print(f"largest difference: forward {float((a - b).abs().max()):.2e}, gradient {float((ga - gb).abs().max()):.2e} "
          f"(values of order {float(a.abs().max()):.1f})")
    times = {name: [] for name in paths}
    for round_ in range(repeats + 2):
        for name, f in paths.items():  # in turns, so that a slow moment falls on both
            start = time.perf_counter()
            maps.grad = None
            f(maps, map_boxes, target_boxes).sum().backward()
            if round_ >= 2:
                times[name].append(time.perf_counter() - start)
    medians = {name: float(np.median(t)) for name, t in times.items()}
    for name, t in medians.items():
        print(f"{name:<24}{1e3 * t:>8.2f} ms forward + backward (median of {repeats}, one thread)")
    print(f"ratio: {medians['grid_sample (today)'] / medians['two matrix products']:.2f}x")
    return medians


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30)
