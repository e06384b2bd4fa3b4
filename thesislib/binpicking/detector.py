"""The object detector ``D_V`` of Chapter 3: a class-agnostic torchvision Faster R-CNN.

Its backbone yields the 256-channel feature map (stride 8) that the relationship modules crop,
as in the thesis. No pretrained weights can be fetched here, so the backbone is a small
convolutional network trained from scratch with the detector on our simulated scenes. For two CPU
cores, the RPN's 3x3 convolution is narrowed to 64 channels, and the box head samples 64 RoIs per
image with one bilinear sample per RoI-align cell (torchvision's CPU RoI-align backward dominates
an iteration otherwise).

- :func:`make_detector` -- the detector (anchors sized for objects of 16-128 pixels).
- :func:`train_detector` -- SGD with momentum and a cosine learning rate, horizontal flips.
- :func:`detect` and :func:`feature_maps` -- boxes with scores, and the backbone's map.
- :func:`average_precision` -- AP at an IoU threshold (all-point interpolated precision-recall
  area, as PASCAL VOC since 2010) and the recall of all detections.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch
from torch import nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.ops import MultiScaleRoIAlign, box_iou
from tqdm.auto import tqdm

FEATURE_STRIDE = 8


class Backbone(nn.Module):
    """Six 3x3 convolutions with batch norm (strides 2, 2, 1, 2, 1, 1: stride 8 in all), then a 1x1
    convolution to ``channels``. Small, because it trains from scratch on two CPU cores."""

    def __init__(self, channels: int = 256, width: int = 32):
        super().__init__()
        layers, cin = [], 3
        plan = ((width // 2, 2), (width, 2), (width, 1), (2 * width, 2), (2 * width, 1), (4 * width, 1))
        for cout, stride in plan:
            layers += [nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)]
            cin = cout
        layers += [nn.Conv2d(cin, channels, 1), nn.ReLU(inplace=True)]
        self.body = nn.Sequential(*layers)
        self.out_channels = channels

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


class LightRPNHead(nn.Module):
    """torchvision's RPN head with a narrower 3x3 convolution (``channels`` -> ``hidden``), which
    is most of a CPU iteration's time at 256 channels."""

    def __init__(self, channels: int, anchors: int, hidden: int = 64):
        super().__init__()
        self.conv = nn.Sequential(nn.Conv2d(channels, hidden, 3, padding=1), nn.ReLU(inplace=True))
        self.cls_logits = nn.Conv2d(hidden, anchors, 1)
        self.bbox_pred = nn.Conv2d(hidden, 4 * anchors, 1)

    def forward(self, features: list[torch.Tensor]):
        hidden = [self.conv(f) for f in features]
        return [self.cls_logits(h) for h in hidden], [self.bbox_pred(h) for h in hidden]


def make_detector(image_size: int, channels: int = 256, width: int = 32, max_detections: int = 50) -> FasterRCNN:
    """A class-agnostic Faster R-CNN (one object class + background) for square images of
    ``image_size`` pixels, which it does not resize."""
    if isinstance(image_size, bool) or not isinstance(image_size, int) or image_size < 32:
        raise ValueError(f"image_size must be an integer >= 32, got {image_size!r}")
    scale = image_size / 256
    sizes = tuple(max(4, int(round(s * scale))) for s in (16, 32, 64, 128))
    anchors = AnchorGenerator(sizes=(sizes,), aspect_ratios=((0.5, 1.0, 2.0),))
    pool = MultiScaleRoIAlign(featmap_names=["0"], output_size=7, sampling_ratio=1)
    return FasterRCNN(Backbone(channels, width), min_size=image_size, max_size=image_size,
                      image_mean=[0.5, 0.5, 0.5], image_std=[0.25, 0.25, 0.25],
                      rpn_anchor_generator=anchors, rpn_head=LightRPNHead(channels, 3 * len(sizes)),
                      box_roi_pool=pool,
                      box_head=TwoMLPHead(channels * 49, 256), box_predictor=FastRCNNPredictor(256, 2),
                      rpn_pre_nms_top_n_train=600, rpn_post_nms_top_n_train=300,
                      rpn_pre_nms_top_n_test=300, rpn_post_nms_top_n_test=150,
                      box_batch_size_per_image=64, box_detections_per_img=max_detections)


def _targets(boxes: Sequence[np.ndarray]) -> list[dict]:
    return [{"boxes": torch.as_tensor(np.asarray(b, np.float32).reshape(-1, 4)),
             "labels": torch.ones(len(b), dtype=torch.int64)} for b in boxes]


def train_detector(model: FasterRCNN, images: torch.Tensor, boxes: Sequence[np.ndarray], iterations: int,
                   batch: int = 4, lr: float = 0.02, seed: int = 0, progress: bool = True) -> list[float]:
    """Train on ``images`` ``(N, 3, S, S)`` in [0, 1] with their ground-truth ``boxes``; returns the
    total loss of each iteration. Batches are drawn at random (seeded); half the images of a batch
    are flipped left-right. SGD (momentum 0.9, weight decay 1e-4), learning rate warmed up over the
    first 5 % of iterations and then cosine-annealed to zero."""
    for name, value, low in (("iterations", iterations, 1), ("batch", batch, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if len(images) != len(boxes) or len(images) == 0:
        raise ValueError(f"images and boxes must be non-empty and of one length; got {len(images)} and {len(boxes)}")
    generator = torch.Generator().manual_seed(seed)
    targets = _targets(boxes)
    params = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.SGD(params, lr=lr, momentum=0.9, weight_decay=1e-4)
    warm = max(1, iterations // 20)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda t: (t + 1) / warm if t < warm else 0.5 * (1 + math.cos(math.pi * (t - warm) / max(1, iterations - warm))))
    width = images.shape[-1]
    model.train()
    losses = []
    for _ in tqdm(range(iterations), desc="training the detector", unit="it", disable=not progress):
        index = torch.randint(len(images), (batch,), generator=generator).tolist()
        flips = torch.rand(batch, generator=generator) < 0.5
        batch_images, batch_targets = [], []
        for k, flip in zip(index, flips.tolist()):
            image, target = images[k], dict(targets[k])
            if flip:
                image = image.flip(-1)
                b = target["boxes"]
                target["boxes"] = torch.stack([width - b[:, 2], b[:, 1], width - b[:, 0], b[:, 3]], dim=1)
            batch_images.append(image)
            batch_targets.append(target)
        loss = sum(model(batch_images, batch_targets).values())
        optimiser.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)
        optimiser.step()
        schedule.step()
        losses.append(float(loss.detach()))
    return losses


@torch.no_grad()
def detect(model: FasterRCNN, images: torch.Tensor, batch: int = 8) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(boxes, scores)`` per image, sorted by decreasing score."""
    model.eval()
    out = []
    for start in range(0, len(images), batch):
        for d in model(list(images[start:start + batch])):
            out.append((d["boxes"].numpy().astype(np.float32), d["scores"].numpy().astype(np.float32)))
    return out


@torch.no_grad()
def feature_maps(model: FasterRCNN, images: torch.Tensor, batch: int = 8) -> torch.Tensor:
    """The backbone's ``(N, channels, S / 8, S / 8)`` maps of the normalised images (eval mode)."""
    model.eval()
    maps = []
    for start in range(0, len(images), batch):
        normalised, _ = model.transform(list(images[start:start + batch]))
        maps.append(model.backbone(normalised.tensors))
    return torch.cat(maps)


def average_precision(gt_boxes: Sequence[np.ndarray], detections: Sequence[tuple[np.ndarray, np.ndarray]],
                      iou_threshold: float = 0.5) -> dict[str, float]:
    """AP and recall of a detector over a set of images.

    Detections of all images are ranked by score; each is a true positive when its best-IoU
    unmatched ground-truth box of the same image has IoU >= ``iou_threshold`` (the VOC/COCO
    greedy rule), else a false positive. AP is the area under the precision-recall curve with
    precision made monotone (all-point interpolation)."""
    if not 0.0 < iou_threshold <= 1.0:
        raise ValueError(f"iou_threshold must be in (0, 1], got {iou_threshold!r}")
    if len(gt_boxes) != len(detections):
        raise ValueError(f"gt_boxes and detections need one entry per image; got {len(gt_boxes)} and {len(detections)}")
    records, n_gt = [], 0
    for gt, (boxes, scores) in zip(gt_boxes, detections):
        gt = torch.as_tensor(np.asarray(gt, np.float32).reshape(-1, 4))
        boxes = torch.as_tensor(np.asarray(boxes, np.float32).reshape(-1, 4))
        n_gt += len(gt)
        order = np.argsort(-np.asarray(scores), kind="stable")
        iou = box_iou(boxes, gt).numpy() if len(gt) and len(boxes) else np.zeros((len(boxes), len(gt)))
        taken = np.zeros(len(gt), dtype=bool)
        for p in order:
            candidates = np.where(taken, -1.0, iou[p]) if len(gt) else np.zeros(0)
            hit = len(gt) > 0 and candidates.max() >= iou_threshold
            if hit:
                taken[int(np.argmax(candidates))] = True
            records.append((float(scores[p]), hit))
    if n_gt == 0:
        return {"ap": float("nan"), "recall": float("nan"), "n_gt": 0, "n_detections": len(records)}
    records.sort(key=lambda r: -r[0])
    hits = np.array([r[1] for r in records], dtype=float)
    tp = np.cumsum(hits)
    recall = tp / n_gt
    precision = tp / np.arange(1, len(hits) + 1)
    envelope = np.maximum.accumulate(precision[::-1])[::-1] if len(hits) else np.zeros(0)
    steps = np.diff(np.concatenate([[0.0], recall]))
    return {"ap": float(np.sum(steps * envelope)), "recall": float(recall[-1]) if len(recall) else 0.0,
            "n_gt": n_gt, "n_detections": len(records)}
