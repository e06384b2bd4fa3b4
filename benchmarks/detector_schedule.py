"""The detector's schedule: AP at IoU 0.5 against training time for a few learning rates and widths.

This is the sweep behind notebook 03's ``detector_lr`` and the book's remark that the linear
scaling rule's rate (0.02 per 16 images, 0.005 at the book's batch of 4) learns too slowly for a
backbone trained from scratch. It trains the detector of :mod:`thesislib.binpicking.detection.detector` on
the book profile's training scenes of both families (the first 160 of 240 per family, notebook
02's data sets, simulated if missing), one setting after another on an otherwise idle machine,
and prints the AP of each on the validation scenes (the 40 after them; the test scenes are never
read) after each third of training, with the training seconds so far, and the recall of the boxes
kept at score 0.5 by the objects' visible pixels at the end.

Run: ``.venv/bin/python benchmarks/detector_schedule.py [iterations] [setting ...]`` where a
setting is ``lr=<rate>,width=<backbone width>[,anchors=data]``; the defaults are the book's 1500
iterations and the four settings behind the book profile's choice (0.04 at width 48).
"""

import sys

import numpy as np
import torch
from torchvision.ops import box_iou

from thesislib.binpicking.sim.dataset import BinSceneDataset, default_root, generate_dataset
from thesislib.binpicking.detection.detector import anchor_sizes_for, average_precision, detect, make_detector, train_detector
from thesislib.binpicking.sim.scenes import SceneConfig

SETTINGS = ("lr=0.005,width=32", "lr=0.02,width=32", "lr=0.04,width=32,anchors=data", "lr=0.04,width=48,anchors=data")
VISIBLE_EDGES = (30, 100, 250, 500, 1000, 10 ** 9)


def load(family: str):
    folder = generate_dataset(default_root(), 240, seed=0, config=SceneConfig(family=family, image_size=256), workers=2)
    data = BinSceneDataset(folder, 240)
    scenes = [data.scene_arrays(k) for k in range(240)]
    images = torch.from_numpy(np.stack([s["rgb"] for s in scenes])).permute(0, 3, 1, 2).contiguous()
    visible = [s["visible_masks"].reshape(len(s["boxes"]), -1).sum(1) for s in scenes]
    return images, [s["boxes"] for s in scenes], visible


def recall_by_visibility(model, images, boxes, visible):
    hits, seen = [], []
    for (b, s), gt, v in zip(detect(model, images), boxes, visible):
        iou = box_iou(torch.as_tensor(gt), torch.as_tensor(b[s >= 0.5])) if (s >= 0.5).any() else torch.zeros(len(gt), 0)
        hits.append((iou.amax(1) >= 0.5).numpy() if iou.shape[1] else np.zeros(len(gt), bool))
        seen.append(v)
    hits, seen = np.concatenate(hits), np.concatenate(seen)
    bins = np.digitize(seen, VISIBLE_EDGES) - 1
    return [f"{hits[bins == k].mean():.2f} of {(bins == k).sum()}" if (bins == k).any() else "—"
            for k in range(len(VISIBLE_EDGES) - 1)]


def main(iterations: int = 1500, settings=SETTINGS) -> None:
    torch.set_num_threads(2)
    data = {family: load(family) for family in ("bin", "table")}
    train, val = slice(0, 160), slice(160, 200)
    images = torch.cat([d[0][train] for d in data.values()])
    boxes = [b for d in data.values() for b in d[1][train]]
    for setting in settings:
        options = dict(item.split("=") for item in setting.split(","))
        torch.manual_seed(0)
        model = make_detector(256, width=int(options.get("width", 32)),
                              anchor_sizes=anchor_sizes_for(boxes) if options.get("anchors") == "data" else None)

        def report(t, seconds):
            aps = {f: average_precision(d[1][val], detect(model, d[0][val]))["ap"] for f, d in data.items()}
            print(f"{setting:34s} iteration {t:5d}  {seconds:6.0f} s  "
                  + "  ".join(f"AP50 {f} {ap:.3f}" for f, ap in aps.items()), flush=True)

        marks = [iterations // 3, 2 * iterations // 3, iterations]
        train_detector(model, images, boxes, iterations, lr=float(options["lr"]), progress=False, checkpoints=marks,
                       on_checkpoint=report)
        for f, d in data.items():
            print(f"{setting:34s} {f}: recall at score 0.5 by visible pixels "
                  + ", ".join(f"[{lo}, {hi}): {r}" for lo, hi, r in zip(VISIBLE_EDGES, VISIBLE_EDGES[1:],
                                                                      recall_by_visibility(model, d[0][val], d[1][val], d[2][val]))))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1500, tuple(sys.argv[2:]) or SETTINGS)
