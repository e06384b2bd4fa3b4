"""Speed of the relationship modules' first step: crop 256 channels then reduce, or reduce then crop.

Both modules start with a 1x1 convolution (256 -> width channels) of RoI-align crops. Because
bilinear sampling commutes with a 1x1 convolution, ``relation_models._crop_1x1`` applies the
convolution to the whole map and crops ``width`` channels. This script times one training step
(forward and backward) of each order on the crops of a batch of 4 scenes like the book's (256
channels at 32 x 32, 12 objects and 80 edge boxes per scene, 14 x 14 crops), measured alternately
in one run, checks that they give the same numbers, and then times a training step of both whole
models on the same batch. Target: reducing first at least 2 times faster at width 16 (the book's
width; at 64 channels the two orders cost about the same, and the script shows it).
Run: ``.venv/bin/python benchmarks/bench_relations.py [repeats]``.
"""

import sys
import time

import torch
from torchvision.ops import roi_align

from thesislib.binpicking.relations.models import GraphNetwork, VmrnBaseline, _crop_1x1, _rois
from thesislib.binpicking.relations.training import SceneRecord, batch_loss

TARGET_RATIO = 2.0


def boxes(generator, n, size=256):
    low = torch.rand(n, 2, generator=generator) * size * 0.7
    wh = 15 + torch.rand(n, 2, generator=generator) * size * 0.25
    return torch.cat([low, (low + wh).clamp(max=size)], 1)


def median_ms(times):
    return sorted(times)[len(times) // 2] * 1000


def main(repeats: int = 20) -> None:
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(0)
    features = torch.randn(4, 256, 32, 32).relu()
    crop_boxes = [boxes(generator, 92) for _ in range(4)]  # 12 vertex and 80 edge boxes per scene
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; 4 scenes, {sum(map(len, crop_boxes))} crops of 14 x 14")
    ok = True
    for width in (16, 64):
        conv = torch.nn.Conv2d(256, width, 1)
        crop_first = lambda: conv(roi_align(features, _rois(crop_boxes), 14, 1 / 8, 1, aligned=True))
        reduce_first = lambda: _crop_1x1(conv, features, crop_boxes, 14, 1 / 8)
        with torch.no_grad():
            gap = float((crop_first() - reduce_first()).abs().max())
        steps = {"crop then reduce": crop_first, "reduce then crop": reduce_first}
        times = {name: [] for name in steps}
        for _ in range(repeats):
            for name, step in steps.items():
                start = time.perf_counter()
                step().square().mean().backward()
                times[name].append(time.perf_counter() - start)
        a, b = median_ms(times["crop then reduce"]), median_ms(times["reduce then crop"])
        print(f"width {width:3d}: crop then reduce {a:6.1f} ms, reduce then crop {b:6.1f} ms (median of {repeats}); "
              f"ratio {a / b:.2f}; largest difference {gap:.1e}")
        if width == 16:
            ok = a / b >= TARGET_RATIO
    records = [SceneRecord(features[k], crop_boxes[k][:12], torch.zeros(0, 2, dtype=torch.long).numpy()) for k in range(4)]
    records[0].edges = torch.tensor([[0, 1], [2, 3]]).numpy()
    for name, model in (("baseline", VmrnBaseline(width=16)), ("graph network", GraphNetwork(width=16))):
        model.train()
        times = []
        for _ in range(max(3, repeats // 4)):
            start = time.perf_counter()
            batch_loss(model, records, 256, 5.0).backward()
            times.append(time.perf_counter() - start)
        print(f"{name}: one training step on the 4 scenes (12 objects each), width 16: {median_ms(times):.0f} ms")
    print(f"target: reduce-then-crop at least {TARGET_RATIO} times faster at width 16: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
