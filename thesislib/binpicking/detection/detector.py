"""The object detector ``D_V`` of Chapter 3: a class-agnostic torchvision Faster R-CNN.

Its backbone yields the 256-channel feature map (stride 8) that the relationship modules crop,
as in the thesis. No pretrained weights can be fetched here, so the backbone is a small
convolutional network trained from scratch with the detector on our simulated scenes. For two CPU
cores, the RPN's 3x3 convolution is narrowed to 64 channels, and the box head samples 64 RoIs per
image with one bilinear sample per RoI-align cell, taken by ``grid_sample``
(:mod:`~thesislib.binpicking.detection.roi_align`: torchvision's CPU RoI-align backward dominated an iteration).

- :func:`make_detector` -- the detector, for RGB or RGB-D input (:func:`depth_channel`), with
  anchors sized to the training boxes (:func:`anchor_sizes_for`) or for objects of 16-128 pixels.
- :func:`train_detector` -- SGD with momentum, warm-up and cosine annealing (the peak rate given,
  or by default the linear scaling rule of Goyal et al., 2017: 0.02 per 16 images), flips of both
  axes, and ground-truth boxes marked *ignored* (crowd-style: neither object nor background).
- :func:`choose_score_threshold` -- the score threshold of the best box F1 on held-out images.
- :func:`detect` and :func:`feature_maps` -- boxes with scores, and the backbone's map.
- :func:`average_precision` -- AP at an IoU threshold (all-point interpolated precision-recall
  area, as PASCAL VOC since 2010) and the recall of all detections.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
import torch
from torch import nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.models.detection.rpn import RegionProposalNetwork
from torchvision.ops import box_iou
from tqdm import tqdm

from ...arguments import integer
from ...training import (VALIDATION_THRESHOLDS, Resume, device_of, random_state, set_random_state, synchronise,
                         warm_up_cosine)
from .roi_align import SingleScaleRoIAlign

FEATURE_STRIDE = 8


class Backbone(nn.Module):
    """Six 3x3 convolutions with batch norm (strides 2, 2, 1, 2, 1, 1: stride 8 in all), then a 1x1
    convolution to ``channels``. Small, because it trains from scratch on two CPU cores."""

    def __init__(self, channels: int = 256, width: int = 32, in_channels: int = 3):
        super().__init__()
        layers, cin = [], in_channels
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


class IgnoringRPN(RegionProposalNetwork):
    """torchvision's RPN, except that ground-truth boxes labelled ``-1`` are *ignored* regions:
    they make no positive anchor (not even as an image's best match), and an anchor that would be
    background but overlaps one of them by at least the background IoU threshold is left out of
    the loss instead. (The box head needs no change: a proposal matched to a box labelled -1 gets
    label -1, which its sampler skips.)"""

    def assign_targets_to_anchors(self, anchors, targets):
        real = [{"boxes": t["boxes"][t["labels"] > 0]} for t in targets]
        labels, matched = super().assign_targets_to_anchors(anchors, real)
        for k, (anchors_k, t) in enumerate(zip(anchors, targets)):
            ignored = t["boxes"][t["labels"] < 0]
            if len(ignored):
                near = box_iou(ignored, anchors_k).amax(0) >= self.proposal_matcher.low_threshold
                labels[k][near & (labels[k] == 0)] = -1.0
        return labels, matched


def anchor_sizes_for(boxes: Sequence[np.ndarray], count: int = 4, low: float = 2.0, high: float = 98.0) -> tuple[int, ...]:
    """``count`` anchor sizes (the side of a square anchor, pixels), spaced geometrically from the
    ``low``-th to the ``high``-th percentile of ``sqrt(area)`` of the training ``boxes``: anchors
    sized to the objects, not to ImageNet's."""
    b = np.concatenate([np.zeros((0, 4))] + [np.asarray(x, np.float64).reshape(-1, 4) for x in boxes])
    if not len(b):
        raise ValueError("boxes must hold at least one box to size the anchors")
    side = np.sqrt(np.clip(b[:, 2] - b[:, 0], 1, None) * np.clip(b[:, 3] - b[:, 1], 1, None))
    lo, hi = np.percentile(side, [low, high])
    return tuple(int(round(v)) for v in np.geomspace(max(4.0, lo), max(4.0, lo, hi), count))


def as_float(images: torch.Tensor) -> torch.Tensor:
    """Images stored as uint8 (a quarter of the memory) or float, as float in [0, 1]."""
    return images.float() / 255.0 if images.dtype == torch.uint8 else images.float()


def make_detector(image_size: int, channels: int = 256, width: int = 32, max_detections: int = 50,
                  in_channels: int = 3, anchor_sizes: Sequence[int] | None = None) -> FasterRCNN:
    """A class-agnostic Faster R-CNN (one object class + background) for square images of
    ``image_size`` pixels, which it does not resize, with ``in_channels`` 3 (RGB) or 4 (RGB and a
    depth channel in [0, 1], see :func:`depth_channel`). ``anchor_sizes``: four sides in pixels
    (:func:`anchor_sizes_for`), else 16-128 scaled to the image size."""
    integer("image_size", image_size, low=32)
    if in_channels not in (3, 4):
        raise ValueError(f"in_channels must be 3 (RGB) or 4 (RGB-D), got {in_channels!r}")
    scale = image_size / 256
    sizes = tuple(max(4, int(round(s * scale))) for s in (16, 32, 64, 128)) if anchor_sizes is None else tuple(anchor_sizes)
    if not sizes or any(isinstance(s, bool) or not isinstance(s, int) or s < 1 for s in sizes):
        raise ValueError(f"anchor_sizes must be positive integers, got {anchor_sizes!r}")
    anchors = AnchorGenerator(sizes=(sizes,), aspect_ratios=((0.5, 1.0, 2.0),))
    pool = SingleScaleRoIAlign("0", output_size=7)  # torchvision's MultiScaleRoIAlign, one sample per cell, faster backward
    model = FasterRCNN(Backbone(channels, width, in_channels), min_size=image_size, max_size=image_size,
                       image_mean=[0.5] * in_channels, image_std=[0.25] * in_channels,
                       rpn_anchor_generator=anchors, rpn_head=LightRPNHead(channels, 3 * len(sizes)),
                       box_roi_pool=pool,
                       box_head=TwoMLPHead(channels * 49, 256), box_predictor=FastRCNNPredictor(256, 2),
                       rpn_pre_nms_top_n_train=600, rpn_post_nms_top_n_train=300,
                       rpn_pre_nms_top_n_test=300, rpn_post_nms_top_n_test=150,
                       box_batch_size_per_image=64, box_detections_per_img=max_detections)
    # the same RPN (torchvision's defaults: IoU 0.7 / 0.3, 256 anchors per image, half positive,
    # NMS at 0.7), with ignored regions
    model.rpn = IgnoringRPN(anchors, model.rpn.head, 0.7, 0.3, 256, 0.5, dict(training=600, testing=300),
                            dict(training=300, testing=150), 0.7)
    return model


def depth_channel(depth: np.ndarray | torch.Tensor, span_m: float = 0.2) -> torch.Tensor:
    """A depth map ``(..., H, W)`` in metres (``inf`` where nothing was hit) as an image channel in
    [0, 1]: 0.5 at the image's median finite depth, ``span_m`` metres nearer at 0 and farther at 1,
    clipped, so that the channel describes the pile's relief whatever the camera's height."""
    d = torch.as_tensor(depth, dtype=torch.float32)
    finite = torch.isfinite(d)
    flat = torch.where(finite, d, torch.nan).flatten(-2)
    median = torch.nanmedian(flat, dim=-1).values.nan_to_num(0.0)[..., None, None]
    out = 0.5 + (d - median) / (2 * span_m)
    return torch.where(finite, out, torch.ones_like(out)).clamp(0.0, 1.0)


def _targets(boxes: Sequence[np.ndarray], ignore: Sequence[np.ndarray] | None) -> list[dict]:
    out = []
    for k, b in enumerate(boxes):
        b = np.asarray(b, np.float32).reshape(-1, 4)
        labels = torch.ones(len(b), dtype=torch.int64)
        if ignore is not None:
            labels[torch.as_tensor(np.asarray(ignore[k], bool).reshape(-1))] = -1
        out.append({"boxes": torch.as_tensor(b), "labels": labels})
    return out


def linear_scaled_lr(batch: int, base: float = 0.02, base_batch: int = 16) -> float:
    """The linear scaling rule: ``base`` per ``base_batch`` images (Detectron's 0.02 for 16)."""
    return base * batch / base_batch


PRECISIONS = ("fp32", "bf16")


def native_bf16(device: str | torch.device = "cpu") -> bool:
    """Whether ``device`` computes in bfloat16 natively: a CPU with AVX-512 BF16 or AMX (oneDNN's
    bfloat16 kernels), a GPU whose arithmetic has it (not emulated). Elsewhere bfloat16 is emulated
    and slower than float32."""
    device = torch.device(device)
    if device.type == "cuda":
        with torch.cuda.device(device):
            return torch.cuda.is_bf16_supported(including_emulation=False)
    return bool(torch.backends.mkldnn.is_available()
                and (torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported()))


def train_detector(model: FasterRCNN, images: torch.Tensor, boxes: Sequence[np.ndarray], iterations: int,
                   batch: int = 4, lr: float | None = None, seed: int = 0, progress: bool = True,
                   ignore: Sequence[np.ndarray] | None = None, warm_up: float = 0.05,
                   device: str | torch.device = "cpu", checkpoints: Sequence[int] = (),
                   on_checkpoint=None, precision: str = "fp32", resume: Resume | None = None) -> list[float]:
    """Train on ``images`` ``(N, C, S, S)`` (uint8, or float in [0, 1]) with their ground-truth ``boxes``; returns the
    total loss of each iteration.

    Parameters
    ----------
    ignore : per image, a boolean ``(N_i,)`` array marking the boxes that are ignored regions
        (see :class:`IgnoringRPN`), or ``None`` (every box is an object).
    lr : the peak learning rate; ``None`` scales 0.02 per 16 images to ``batch``
        (:func:`linear_scaled_lr`).
    warm_up : the share of iterations over which the rate rises linearly to ``lr``; it is then
        cosine-annealed to zero.
    device : where the model and each batch are put; ``images`` (a tensor, or any sequence of
        ``(C, S, S)`` tensors, such as a ``ConcatDataset`` of views) may stay on the CPU.
    checkpoints, on_checkpoint : ``on_checkpoint(iteration, seconds)`` is called after each of
        those iteration counts with the training time so far (its own time not counted).
    precision : ``"fp32"``, or ``"bf16"``: the forward pass under ``torch.autocast`` in bfloat16
        (mixed precision: the weights, the optimiser and the loss stay float32; convolutions and
        matrix products run in bfloat16, faster on a CPU with AMX or AVX-512 BF16:
        ``benchmarks/bench_chapter3_runs.py`` measures it).
    resume : a :class:`~thesislib.training.Resume` file: the training state is saved there as it
        goes and read back when training starts again, so that a killed job continues (with the
        numbers of an uninterrupted run); :func:`thesislib.jobs.execute` deletes it once the
        job's output folder is written.

    Batches are drawn at random (seeded); each image is flipped left-right and top-bottom with
    probability 1/2 each (a top-down view of a pile has no preferred side). SGD with momentum 0.9
    and weight decay 1e-4, gradients clipped to norm 10."""
    for name, value, low in (("iterations", iterations, 1), ("batch", batch, 1)):
        integer(name, value, low=low)
    if len(images) != len(boxes) or len(images) == 0:
        raise ValueError(f"images and boxes must be non-empty and of one length; got {len(images)} and {len(boxes)}")
    if ignore is not None and len(ignore) != len(boxes):
        raise ValueError(f"ignore needs one entry per image; got {len(ignore)} for {len(boxes)} images")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}; got {precision!r}")
    if not 0.0 <= warm_up < 1.0:
        raise ValueError(f"warm_up must be in [0, 1), got {warm_up!r}")
    lr = linear_scaled_lr(batch) if lr is None else lr
    if not lr > 0:
        raise ValueError(f"lr must be positive, got {lr!r}")
    device = torch.device(device)
    model.to(device)
    generator = torch.Generator().manual_seed(seed)
    targets = _targets(boxes, ignore)
    params = [p for p in model.parameters() if p.requires_grad]
    optimiser = torch.optim.SGD(params, lr=lr, momentum=0.9, weight_decay=1e-4)
    schedule = warm_up_cosine(optimiser, iterations, warm_up)
    size = images[0].shape[-1]
    marks, seconds, losses, first = set(checkpoints), 0.0, [], 1
    state = resume.load(device) if resume is not None else None
    if state is not None:  # a killed run's state: continue from its iteration
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        generator.set_state(state["generator"])
        set_random_state(state["rng"])
        first, seconds, losses = state["t"] + 1, state["seconds"], list(state["losses"])
    model.train()
    # disable=None: a bar on a terminal only, never in an executed notebook's page
    for t in tqdm(range(first, iterations + 1), desc="training the detector", unit="it", disable=None if progress else True):
        start = time.perf_counter()
        index = torch.randint(len(images), (batch,), generator=generator).tolist()
        flips = (torch.rand(batch, 2, generator=generator) < 0.5).tolist()
        batch_images, batch_targets = [], []
        for k, (flip_x, flip_y) in zip(index, flips):
            image, b = as_float(images[k].to(device)), targets[k]["boxes"]
            if flip_x:
                image, b = image.flip(-1), torch.stack([size - b[:, 2], b[:, 1], size - b[:, 0], b[:, 3]], dim=1)
            if flip_y:
                image, b = image.flip(-2), torch.stack([b[:, 0], size - b[:, 3], b[:, 2], size - b[:, 1]], dim=1)
            batch_images.append(image)
            batch_targets.append({"boxes": b.to(device), "labels": targets[k]["labels"].to(device)})
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=precision == "bf16"):
            loss = sum(model(batch_images, batch_targets).values())
        optimiser.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)
        optimiser.step()
        schedule.step()
        losses.append(float(loss.detach()))
        synchronise(device)
        seconds += time.perf_counter() - start
        if t in marks and on_checkpoint is not None:
            on_checkpoint(t, seconds)
            model.train()
        if resume is not None and t < iterations and resume.due():
            resume.save({"t": t, "seconds": seconds, "losses": losses, "model": model.state_dict(),
                         "optimiser": optimiser.state_dict(), "schedule": schedule.state_dict(),
                         "generator": generator.get_state(), "rng": random_state()}, device)
    return losses


@torch.no_grad()
def detect(model: FasterRCNN, images: torch.Tensor, batch: int = 8) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(boxes, scores)`` per image, sorted by decreasing score."""
    model.eval()
    device = device_of(model)
    out = []
    for start in range(0, len(images), batch):
        for d in model(list(as_float(images[start:start + batch].to(device)))):
            out.append((d["boxes"].cpu().numpy().astype(np.float32), d["scores"].cpu().numpy().astype(np.float32)))
    return out


@torch.no_grad()
def feature_maps(model: FasterRCNN, images: torch.Tensor, batch: int = 8,
                 dtype: torch.dtype = torch.float32, spill_bytes: float | None = None, folder=None) -> torch.Tensor:
    """The backbone's ``(N, channels, S / 8, S / 8)`` maps of the normalised images (eval mode),
    on the model's device, stored as ``dtype`` (``torch.float16`` halves their memory; the
    relationship modules cast each crop back to float32).

    On the CPU, maps larger than ``spill_bytes`` are written to a file in ``folder`` that is
    memory-mapped and unlinked at once (:func:`disk_backed`): the operating system keeps what fits
    in memory and reads the rest back from disk, so a data set's maps need not fit in RAM."""
    model.eval()
    device = device_of(model)
    maps = None  # filled in place: no second copy of the maps, even for a moment
    for start in range(0, len(images), batch):
        normalised, _ = model.transform(list(as_float(images[start:start + batch].to(device))))
        chunk = model.backbone(normalised.tensors).to(dtype)
        if maps is None:
            shape = (len(images), *chunk.shape[1:])
            size = math.prod(shape) * chunk.element_size()
            if device.type == "cpu" and spill_bytes is not None and size > spill_bytes:
                maps = disk_backed(shape, dtype, folder)
            else:
                maps = torch.empty(shape, dtype=dtype, device=device)
        maps[start:start + len(chunk)] = chunk
    return maps if maps is not None else torch.empty(0, model.backbone.out_channels, 0, 0, dtype=dtype)


def disk_backed(shape: Sequence[int], dtype: torch.dtype, folder=None) -> torch.Tensor:
    """A CPU tensor of ``shape`` backed by a memory-mapped file in ``folder`` (default: the
    system's temporary folder) that is unlinked at once, so it vanishes with the tensor."""
    import tempfile

    numpy_dtype = torch.empty(0, dtype=dtype).numpy().dtype
    with tempfile.NamedTemporaryFile(dir=folder, prefix="maps-", suffix=".bin") as handle:
        array = np.memmap(handle.name, dtype=numpy_dtype, mode="w+", shape=tuple(shape))
    return torch.from_numpy(array)


def _ranked_hits(gt_boxes: Sequence[np.ndarray], detections: Sequence[tuple[np.ndarray, np.ndarray]],
                 iou_threshold: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Scores and hit flags of all detections, highest score first, and the number of ground-truth
    boxes: within an image, detections in decreasing score each take the unmatched ground-truth box
    of highest IoU if that IoU is at least ``iou_threshold`` (the VOC/COCO greedy rule)."""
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
    records.sort(key=lambda r: -r[0])
    return np.array([r[0] for r in records]), np.array([r[1] for r in records], dtype=bool), n_gt


def average_precision(gt_boxes: Sequence[np.ndarray], detections: Sequence[tuple[np.ndarray, np.ndarray]],
                      iou_threshold: float = 0.5) -> dict[str, float]:
    """AP and recall of a detector over a set of images.

    Detections of all images are ranked by score; each is a true positive when its best-IoU
    unmatched ground-truth box of the same image has IoU >= ``iou_threshold`` (the VOC/COCO
    greedy rule), else a false positive. AP is the area under the precision-recall curve with
    precision made monotone (all-point interpolation)."""
    _, hits, n_gt = _ranked_hits(gt_boxes, detections, iou_threshold)
    if n_gt == 0:
        return {"ap": float("nan"), "recall": float("nan"), "n_gt": 0, "n_detections": len(hits)}
    tp = np.cumsum(hits)
    recall = tp / n_gt
    precision = tp / np.arange(1, len(hits) + 1)
    envelope = np.maximum.accumulate(precision[::-1])[::-1] if len(hits) else np.zeros(0)
    steps = np.diff(np.concatenate([[0.0], recall]))
    return {"ap": float(np.sum(steps * envelope)), "recall": float(recall[-1]) if len(recall) else 0.0,
            "n_gt": n_gt, "n_detections": len(hits)}


SCORE_THRESHOLDS = VALIDATION_THRESHOLDS  # the score thresholds chosen among on held-out images


def choose_score_threshold(gt_boxes: Sequence[np.ndarray], detections: Sequence[tuple[np.ndarray, np.ndarray]],
                           iou_threshold: float = 0.5, grid: Sequence[float] = SCORE_THRESHOLDS) -> dict[str, float]:
    """The score threshold of ``grid`` that maximises the box F1 (detections at or above it,
    matched as in :func:`average_precision`), for images that neither trained the detector nor
    are reported on (held-out training scenes). Ties go to the lowest threshold. Returns
    ``threshold``, ``f1``, ``precision`` and ``recall`` there."""
    scores, hits, n_gt = _ranked_hits(gt_boxes, detections, iou_threshold)
    if n_gt == 0:
        raise ValueError("gt_boxes hold no box: the box F1 is undefined")
    best = None
    for t in sorted(grid):
        kept = scores >= t  # the greedy matching keeps its pairs: a detection's match depends on higher scores only
        tp, n = int(hits[kept].sum()), int(kept.sum())
        precision, recall = (tp / n if n else 0.0), tp / n_gt
        f1 = 2 * precision * recall / (precision + recall) if tp else 0.0
        if best is None or f1 > best["f1"]:
            best = {"threshold": float(t), "f1": f1, "precision": precision, "recall": recall}
    return best


def drop_ignored(boxes: np.ndarray, scores: np.ndarray, gt_boxes: np.ndarray, ignored: np.ndarray,
                 iou_threshold: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The detections ``(boxes, scores)`` of one image without those whose best-IoU ground-truth
    box is an ``ignored`` one at IoU >= ``iou_threshold``: scoring against the ground truth with
    the ignored objects removed then counts a detection of one neither as found nor as invented
    (COCO's treatment of its crowd regions)."""
    boxes, scores = np.asarray(boxes, np.float32).reshape(-1, 4), np.asarray(scores, np.float32)
    gt, ignored = np.asarray(gt_boxes, np.float32).reshape(-1, 4), np.asarray(ignored, bool).reshape(-1)
    if not len(boxes) or not ignored.any():
        return boxes, scores
    iou = box_iou(torch.as_tensor(boxes), torch.as_tensor(gt)).numpy()
    best = iou.argmax(1)
    drop = ignored[best] & (iou[np.arange(len(boxes)), best] >= iou_threshold)
    return boxes[~drop], scores[~drop]
