"""One training step of each of the four model families, at the sizes of the ``book`` profile, so that
a speed regression in any of them shows up as a number.

- the detector of notebook 03 (Faster R-CNN, 256 x 256 images, backbone width 48, batches of 4,
  SGD with momentum);
- the relationship modules of notebook 03 (GN and VMRN-like baseline, width 16, 4 scenes of 12
  objects on 256-channel maps at 32 x 32, AdamW);
- the circle RPNs of notebook 05 (planar and spherical, c = 13, batches of 32 caps on the 32 x 32
  Driscoll-Healy grid, Adam);
- the distance module D_d of notebook 06 (640 x 360 frames, 4 per batch, 8 vehicles and 28 pairs
  each, crops of 32 pixels, Adam).

Each step is forward, backward and an optimiser step on random inputs of the right shapes. The
steps of all the models are timed in turns (one step of each, ``repeats`` times, after two
warm-up rounds), so a slow moment of the shared machine falls on all of them alike. The script
prints each model's median and its spread. Run alone, with nothing else on the machine:
``.venv/bin/python benchmarks/bench_training_steps.py [repeats]``.
"""

import sys
import time

import numpy as np
import torch

from thesislib.binpicking.detection.detector import make_detector
from thesislib.binpicking.relations.arms import make_model
from thesislib.binpicking.relations.training import SceneRecord, batch_loss
from thesislib.spherical.caps import random_caps
from thesislib.spherical.rpn import CircleRPN, loss_fn, targets
from thesislib.traffic.distance import DistanceModule


def detector_step(box_roi_pool=None):
    """``box_roi_pool``: another RoI pooling of the box head (benchmarks/bench_chapter3_runs.py)."""
    torch.manual_seed(0)
    model = make_detector(256, width=48)
    if box_roi_pool is not None:
        model.roi_heads.box_roi_pool = box_roi_pool
    model.train()
    opt = torch.optim.SGD(model.parameters(), lr=0.01, momentum=0.9)
    images = list(torch.rand(4, 3, 256, 256))
    gen = torch.Generator().manual_seed(1)
    goals = []
    for _ in images:
        low = torch.rand(10, 2, generator=gen) * 200
        goals.append({"boxes": torch.cat([low, low + 20 + torch.rand(10, 2, generator=gen) * 36], 1),
                      "labels": torch.ones(10, dtype=torch.int64)})

    def step() -> float:
        opt.zero_grad()
        loss = sum(model(images, goals).values())
        loss.backward()
        opt.step()
        return float(loss.detach())
    return step


def relation_step(kind):
    torch.manual_seed(0)
    model = make_model(kind, 16, 4.0)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(2)
    records = []
    for _ in range(4):
        low = torch.rand(12, 2, generator=gen) * 180
        boxes = torch.cat([low, low + 20 + torch.rand(12, 2, generator=gen) * 56], 1)
        records.append(SceneRecord(torch.randn(256, 32, 32, generator=gen).half(), boxes, np.array([[0, 1], [1, 0], [2, 3]])))

    def step():
        opt.zero_grad()
        batch_loss(model, records, 256, 5.0).backward()
        opt.step()
    return step


def rpn_step(kind):
    torch.manual_seed(0)
    model = CircleRPN(kind, 13)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    caps = random_caps(32, np.random.default_rng(3))
    images, goal = torch.as_tensor(caps.images), targets(caps)

    def step():
        opt.zero_grad()
        loss_fn(model, images, goal).backward()
        opt.step()
    return step


def distance_step():
    torch.manual_seed(0)
    model = DistanceModule(use_pixels=True, crop_size=32)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(4)
    images = torch.rand(4, 3, 360, 640, generator=gen)
    index = torch.arange(4).repeat_interleave(8)
    low = torch.rand(32, 2, generator=gen) * torch.tensor([560.0, 300.0])
    boxes = torch.cat([low, low + 20 + torch.rand(32, 2, generator=gen) * 60], 1)
    pairs = torch.tensor([(f * 8 + a, f * 8 + b) for f in range(4) for a in range(8) for b in range(a + 1, 8)])
    target = torch.rand(len(pairs), generator=gen) * 30

    def step():
        opt.zero_grad()
        _, _, d = model(images, index, boxes, pairs)
        torch.nn.functional.smooth_l1_loss(d, target).backward()
        opt.step()
    return step


def timed_in_turns(steps: dict, repeats: int) -> dict[str, list[float]]:
    """Seconds of ``repeats`` calls of each step, one call of each in turn, after two warm-up rounds."""
    times = {name: [] for name in steps}
    for round_ in range(repeats + 2):
        for name, step in steps.items():
            start = time.perf_counter()
            step()
            if round_ >= 2:  # two warm-up rounds
                times[name].append(time.perf_counter() - start)
    return times


def main(repeats: int = 10) -> dict:
    steps = {"detector (03)": detector_step(), "GN (03)": relation_step("gn"), "baseline (03)": relation_step("baseline"),
             "planar RPN, c = 13 (05)": rpn_step("planar"), "spherical RPN, c = 13 (05)": rpn_step("spherical"),
             "D_d (06)": distance_step()}
    times = timed_in_turns(steps, repeats)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread(s); one training step, {repeats} repeats each")
    print(f"{'model':<28}{'median':>10}{'min':>10}{'max':>10}")
    for name, t in times.items():
        print(f"{name:<28}{1e3 * np.median(t):>8.1f}ms{1e3 * min(t):>8.1f}ms{1e3 * max(t):>8.1f}ms")
    return {name: float(np.median(t)) for name, t in times.items()}


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
