"""Training and evaluating the relationship modules on cached feature maps (notebook 03).

The detector is trained once; its backbone is then frozen and each scene's feature map is computed
once and kept (a :class:`SceneRecord`), with the detector's boxes. Both relationship modules train
on those maps with ground-truth boxes (as the thesis), with a binary cross-entropy whose positive
weight comes from the negative-to-positive ratio of the candidate pairs of the training scenes
(the class imbalance; :func:`positive_weight`). They are evaluated with the ground-truth boxes and
with the detector's boxes, under the thesis's metric
(:func:`thesislib.graphs.metrics.edge_confusion`) and VMRN's
(:func:`~thesislib.graphs.metrics.vmrn_confusion`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ...arguments import integer
from ...graphs.metrics import EdgeConfusion, VmrnConfusion, assign_vertices, edge_confusion, vmrn_confusion
from ...stats import f1_from_counts
from ...training import VALIDATION_THRESHOLDS, Resume, device_of, random_state, set_random_state, synchronise
from .models import ordered_pairs, pair_targets

BOXES = ("gt", "pred")
DIFFICULTY_TAGS = ("cycles", "occluded_boundary", "small_overlap")


@dataclass
class SceneRecord:
    """One scene as the relationship modules see it."""

    features: torch.Tensor  # (C, h, w), the frozen backbone's map
    boxes: torch.Tensor  # (n, 4) ground-truth boxes, pixels
    edges: np.ndarray  # (E, 2) ground-truth obstruction edges
    pred_boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))  # sorted by score
    tags: dict = field(default_factory=dict)
    physical_edges: np.ndarray | None = None


def make_records(features: torch.Tensor, scenes: Sequence[dict], detections=None,
                 score_threshold: float = 0.5) -> list[SceneRecord]:
    """Records from feature maps, scene arrays (:meth:`BinSceneDataset.scene_arrays`) and
    optionally the detector's ``(boxes, scores)``, kept where the score is at least
    ``score_threshold``."""
    if len(features) != len(scenes) or (detections is not None and len(detections) != len(scenes)):
        raise ValueError("features, scenes and detections need one entry per scene")
    out = []
    for k, s in enumerate(scenes):
        pred = np.zeros((0, 4), np.float32)
        if detections is not None:
            boxes, scores = detections[k]
            pred = np.asarray(boxes, np.float32)[np.asarray(scores) >= score_threshold]
        physical = s.get("physical_edges")
        out.append(SceneRecord(features[k], torch.as_tensor(np.asarray(s["boxes"], np.float32)),
                               np.asarray(s["edges"], np.int64).reshape(-1, 2), pred, s.get("tags", {}),
                               None if physical is None else np.asarray(physical, np.int64).reshape(-1, 2)))
    return out


def kept_detections(detections, score_threshold: float) -> list[np.ndarray]:
    """Per scene, the boxes of the detector's ``(boxes, scores)`` whose score is at least
    ``score_threshold`` (as :func:`make_records` keeps them)."""
    return [np.asarray(boxes, np.float32).reshape(-1, 4)[np.asarray(scores) >= score_threshold]
            for boxes, scores in detections]


def with_detections(records: Sequence[SceneRecord], detections, score_threshold: float) -> list[SceneRecord]:
    """``records`` with their detector boxes kept again from ``score_threshold`` out of the
    detector's ``(boxes, scores)`` of each scene (``detections``, one per record): the records
    :func:`make_records` would have made at that threshold, sharing the maps and labels."""
    if len(detections) != len(records):
        raise ValueError(f"detections need one entry per record: {len(detections)} and {len(records)}")
    return [replace(r, pred_boxes=kept) for r, kept in zip(records, kept_detections(detections, score_threshold))]


def _reindexed(edges: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """``edges`` between kept vertices only, renumbered over the kept vertices."""
    index = np.full(len(keep), -1)
    index[keep] = np.arange(int(keep.sum()))
    edges = index[np.asarray(edges, np.int64).reshape(-1, 2)]
    return edges[(edges >= 0).all(1)]


def fragment_free_counts(records: Sequence[SceneRecord], probabilities, threshold: float,
                         fragments: Sequence[np.ndarray], iou_threshold: float = 0.5) -> np.ndarray:
    """Per-scene ``tp, fp, fn`` ``(scenes, 3)`` of the edges predicted on the detector's boxes (the
    ``probabilities`` of :func:`edge_probabilities` with ``boxes="pred"``, at ``threshold``), scored
    as if the ground-truth objects marked in ``fragments`` (one boolean ``(n,)`` array per record)
    had never been labelled: they and their edges leave the ground truth, and the detections the
    thesis's metric assigns to them (its one-to-one IoU assignment) leave the predictions, with every
    predicted edge that touches one. The predictions themselves are the headline's, made with all
    the detections: only the scoring changes."""
    out = np.zeros((len(records), 3), np.int64)
    for k, (r, (pairs, p), frag) in enumerate(zip(records, probabilities, fragments)):
        frag = np.asarray(frag, bool).reshape(-1)
        gt, pred = r.boxes.numpy(), np.asarray(r.pred_boxes, np.float32).reshape(-1, 4)
        if len(frag) != len(gt):
            raise ValueError(f"fragments of record {k} mark {len(frag)} objects; it has {len(gt)}")
        _, pred_to_gt = assign_vertices(gt, pred, iou_threshold)
        keep_pred = ~((pred_to_gt >= 0) & frag[np.maximum(pred_to_gt, 0)]) if len(pred) else np.zeros(0, bool)
        predicted = np.asarray(pairs, np.int64).reshape(-1, 2)[np.asarray(p) >= threshold]
        c = edge_confusion(gt[~frag], _reindexed(r.edges, ~frag), pred[keep_pred], _reindexed(predicted, keep_pred),
                           iou_threshold)
        out[k] = c.tp, c.fp_total, c.fn_total
    return out


def _batches(n: int, batch: int):
    for start in range(0, n, batch):
        yield range(start, min(n, start + batch))


IMBALANCE = ("ratio", "sqrt", "none")


def positive_weight(model: nn.Module, records: Sequence[SceneRecord], image_size: int,
                    imbalance: str = "ratio") -> float:
    """The loss's weight of a positive pair: ``ratio``, the negatives per positive among the pairs
    ``model`` scores on ``records`` (so both classes weigh the same in the loss); ``sqrt``, its
    square root (half-way, on a log scale, to no weighting); ``none``, 1."""
    if imbalance not in IMBALANCE:
        raise ValueError(f"imbalance must be one of {', '.join(IMBALANCE)}; got {imbalance!r}")
    pos = neg = 0
    for r in records:
        t = pair_targets(model.candidate_pairs(r.boxes, image_size), r.edges, len(r.boxes))
        pos += int(t.sum())
        neg += int(len(t) - t.sum())
    ratio = max(1.0, neg / max(1, pos))
    return {"ratio": ratio, "sqrt": ratio ** 0.5, "none": 1.0}[imbalance]


def _inputs(records: Sequence[SceneRecord], box_list: Sequence, device: torch.device):
    """A batch on ``device``: the records' maps (stored in any precision) as float32, and boxes."""
    features = torch.stack([r.features for r in records]).to(device=device, dtype=torch.float32)
    return features, [torch.as_tensor(b, dtype=torch.float32).to(device) for b in box_list]


def batch_loss(model: nn.Module, records: Sequence[SceneRecord], image_size: int, pos_weight: float) -> torch.Tensor:
    device = device_of(model)
    features, boxes = _inputs(records, [r.boxes for r in records], device)
    outputs = model(features, boxes, image_size)
    logits = torch.cat([lg for _, lg in outputs])
    targets = torch.cat([pair_targets(p, r.edges, len(r.boxes)) for (p, _), r in zip(outputs, records)])
    return nn.functional.binary_cross_entropy_with_logits(logits, targets,
                                                          pos_weight=torch.tensor(pos_weight, device=device))


@torch.no_grad()
def edge_probabilities(model: nn.Module, records: Sequence[SceneRecord], image_size: int, boxes: str = "gt",
                       batch: int = 8) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per record, the ordered pairs ``(k, 2)`` that ``model`` scores on its ground-truth or
    predicted boxes and their probabilities ``(k,)``: one forward pass, any threshold after."""
    if boxes not in BOXES:
        raise ValueError(f"boxes must be one of {', '.join(BOXES)}; got {boxes!r}")
    model.eval()
    out = []
    for index in _batches(len(records), batch):
        chunk = [records[k] for k in index]
        features, box_list = _inputs(chunk, [r.boxes if boxes == "gt" else r.pred_boxes for r in chunk],
                                     device_of(model))
        outputs = model(features, box_list, image_size)
        out += [(pairs.cpu().numpy().reshape(-1, 2), torch.sigmoid(logits).cpu().numpy()) for pairs, logits in outputs]
    return out


def threshold_edges(probabilities: Sequence[tuple[np.ndarray, np.ndarray]], threshold: float = 0.5) -> list[np.ndarray]:
    """The pairs of :func:`edge_probabilities` whose probability is at least ``threshold``."""
    return [pairs[p >= threshold] for pairs, p in probabilities]


def scene_counts(records: Sequence[SceneRecord], predicted: Sequence[np.ndarray], boxes: str = "gt") -> np.ndarray:
    """The thesis's ``tp, fp, fn`` of each scene, ``(scenes, 3)`` (every false positive and negative
    type counted): the items of :func:`thesislib.stats.compare_f1`."""
    out = np.zeros((len(records), 3), np.int64)
    for k, (r, p) in enumerate(zip(records, predicted)):
        pb = r.boxes.numpy() if boxes == "gt" else r.pred_boxes
        c = edge_confusion(r.boxes.numpy(), r.edges, pb, p)
        out[k] = c.tp, c.fp_total, c.fn_total
    return out


THRESHOLDS = VALIDATION_THRESHOLDS  # the edge thresholds chosen among on validation scenes


def choose_threshold(records: Sequence[SceneRecord], probabilities, boxes: str = "gt",
                     grid: Sequence[float] = THRESHOLDS) -> tuple[float, float]:
    """The decision threshold of ``grid`` with the highest data-set F1 on ``records`` (validation
    scenes, never the reported ones) and that F1; ties go to the threshold nearest 0.5."""
    best = None
    for t in sorted(grid, key=lambda t: abs(t - 0.5)):
        f1 = float(f1_from_counts(scene_counts(records, threshold_edges(probabilities, t), boxes)[None])[0])
        if best is None or f1 > best[1]:
            best = (float(t), float(f1))
    return best


def edge_average_precision(records: Sequence[SceneRecord], probabilities) -> float:
    """Average precision of the directed edges with ground-truth boxes, threshold-free: the scored
    pairs of all scenes ranked by probability, and the mean over *all* true edges of the precision
    at the rank where each is found. A true edge the model never scores (the graph network's pairs
    without a defined B∩m) is never found and adds 0, so the score is comparable between a model
    that scores every pair and one that does not. (scikit-learn's ``average_precision_score`` would
    rank such an edge last instead of never.) Tied probabilities form one step."""
    scores, hits, positives = [], [], 0
    for r, (pairs, p) in zip(records, probabilities):
        truth = {tuple(e) for e in np.asarray(r.edges).reshape(-1, 2).tolist()}
        positives += len(truth)
        scores.append(np.asarray(p, float))
        hits.append(np.array([tuple(q) in truth for q in pairs.tolist()], bool))
    if not positives:
        raise ValueError("records hold no true edge: average precision is undefined")
    scores, hits = np.concatenate(scores), np.concatenate(hits)
    # one step per distinct score, highest first: tied pairs are retrieved together, so the order of
    # the scenes and pairs does not matter (the step-wise sum scikit-learn also uses)
    levels, group = np.unique(-scores, return_inverse=True)
    found = np.bincount(group, weights=hits, minlength=len(levels))
    retrieved = np.cumsum(np.bincount(group, minlength=len(levels)))
    precision = np.cumsum(found) / retrieved
    return float(np.sum(found * precision) / positives)


def predict_edges(model: nn.Module, records: Sequence[SceneRecord], image_size: int, boxes: str = "gt",
                  threshold: float = 0.5, batch: int = 8) -> list[np.ndarray]:
    """The predicted edges ``(k, 2)`` of each record, on its ground-truth or predicted boxes: the
    scored pairs whose sigmoid is at least ``threshold``."""
    return threshold_edges(edge_probabilities(model, records, image_size, boxes, batch), threshold)


def score(records: Sequence[SceneRecord], predicted: Sequence[np.ndarray], boxes: str = "gt",
          labels: str = "occlusion") -> dict:
    """The thesis's confusion (summed over scenes) and VMRN's, with their scores.

    ``labels``: ``"occlusion"`` (the scenes' edges) or ``"physical"`` (their lift label)."""
    thesis, vmrn = EdgeConfusion(images=0), VmrnConfusion(images=0)
    for r, p in zip(records, predicted):
        gt_edges = r.edges if labels == "occlusion" else r.physical_edges
        pb = r.boxes.numpy() if boxes == "gt" else r.pred_boxes
        thesis = thesis + edge_confusion(r.boxes.numpy(), gt_edges, pb, p)
        vmrn = vmrn + vmrn_confusion(r.boxes.numpy(), gt_edges, pb, p)
    return {"thesis": {**thesis.as_dict(), **thesis.scores()}, "vmrn": vmrn.as_dict()}


def oracle_edges(record: SceneRecord, iou_threshold: float = 0.5) -> np.ndarray:
    """The edges a perfect relationship module would predict on the detector's boxes: each true
    edge whose two objects are both assigned a detection (the thesis's metric's one-to-one IoU
    assignment), between those detections. Its F1 is the ceiling that the detector leaves."""
    gt_to_pred, _ = assign_vertices(record.boxes.numpy(), np.asarray(record.pred_boxes, np.float32).reshape(-1, 4),
                                    iou_threshold)
    edges = gt_to_pred[np.asarray(record.edges, np.int64).reshape(-1, 2)] if len(gt_to_pred) else np.zeros((0, 2), np.int64)
    return edges[(edges >= 0).all(1)]


def detection_records(records: Sequence[SceneRecord], iou_threshold: float = 0.5, min_boxes: int = 2) -> list[SceneRecord]:
    """Training records on the detector's boxes instead of the ground truth's: each record's kept
    detections become its boxes, and its edges are the true edges between the detections assigned
    to their two objects (the thesis's one-to-one IoU assignment, :func:`oracle_edges`); a detection
    assigned to no object has no edge. Scenes with fewer than ``min_boxes`` detections hold no pair
    to learn from and are left out."""
    return [SceneRecord(r.features, torch.as_tensor(np.asarray(r.pred_boxes, np.float32).reshape(-1, 4)),
                        oracle_edges(r, iou_threshold), tags=r.tags)
            for r in records if len(r.pred_boxes) >= min_boxes]


def ceiling_counts(records: Sequence[SceneRecord]) -> np.ndarray:
    """Per-scene ``(tp, fp, fn)`` of the perfect relationship module on the detector's boxes
    (:func:`oracle_edges`), shape ``(scenes, 3)``: the items of :func:`thesislib.stats.compare_f1`."""
    return scene_counts(records, [oracle_edges(r) for r in records], "pred")


def trivial_scores(records: Sequence[SceneRecord], boxes: str = "gt") -> dict[str, dict]:
    """The thesis's scores of predicting no edge at all and of predicting every ordered pair, and
    with the detector's boxes (``boxes="pred"``) also of the perfect relationship module
    (:func:`oracle_edges`), the ceiling the detector leaves."""
    out = {}
    for name in ("all_negative", "all_positive"):
        predicted = []
        for r in records:
            n = len(r.boxes) if boxes == "gt" else len(r.pred_boxes)
            predicted.append(np.zeros((0, 2), np.int64) if name == "all_negative" else ordered_pairs(n).numpy())
        out[name] = score(records, predicted, boxes)["thesis"]
    if boxes == "pred":
        out["oracle"] = score(records, [oracle_edges(r) for r in records], boxes)["thesis"]
    return out


def edge_box_coverage(model: nn.Module, records: Sequence[SceneRecord], image_size: int) -> float:
    """The share of ground-truth edges of ``records`` that ``model`` scores (for the graph network:
    those whose ``B∩m`` is defined), an upper bound on its recall with ground-truth boxes."""
    covered = total = 0
    for r in records:
        pairs = {tuple(p) for p in model.candidate_pairs(r.boxes, image_size).tolist()}
        covered += sum(tuple(e) in pairs for e in r.edges.tolist())
        total += len(r.edges)
    return covered / max(1, total)


def evaluate(model: nn.Module, sets: dict[str, tuple[Sequence[SceneRecord], str]], image_size: int) -> dict:
    """F1 (thesis's metric) for each named ``(records, boxes)`` set."""
    return {name: score(recs, predict_edges(model, recs, image_size, boxes), boxes)["thesis"]["f1"]
            for name, (recs, boxes) in sets.items()}


def train_relations(model: nn.Module, records: Sequence[SceneRecord], image_size: int, iterations: int,
                    batch: int = 4, lr: float = 1e-3, seed: int = 0, imbalance: str = "ratio",
                    checkpoints: Sequence[int] = (),
                    on_checkpoint: Callable[[nn.Module], dict] | None = None, progress: bool = True,
                    device: str | torch.device | None = None, resume: Resume | None = None) -> dict:
    """AdamW (weight decay 1e-4) with a cosine learning rate over ``iterations`` batches of
    ``batch`` scenes, taken in order from shuffled passes over ``records`` (seeded), and the
    positive weight of :func:`positive_weight` with ``imbalance``. At each iteration count in
    ``checkpoints`` (0 = before training) ``on_checkpoint(model)`` is called and its result kept. Returns ``{"loss": [...],
    "checkpoints": [...], "evaluations": [...], "pos_weight": w, "seconds": s}``; ``seconds`` counts
    training only. The model moves to ``device`` (default: where it is); the records' maps may stay
    on the CPU, each batch is moved. With ``resume`` (a :class:`~thesislib.training.Resume` file)
    the state is saved as training goes and read back when it starts again, so that a killed job
    continues with the numbers of an uninterrupted run."""
    for name, value in (("iterations", iterations), ("batch", batch)):
        integer(name, value, low=1)
    if not records:
        raise ValueError("records must hold at least one training scene")
    bad = [c for c in checkpoints if not 0 <= c <= iterations]
    if bad:
        raise ValueError(f"checkpoints must lie in [0, iterations={iterations}], got {bad}")
    if device is not None:
        model.to(device)
    device = device_of(model)
    generator = torch.Generator().manual_seed(seed)
    weight = positive_weight(model, records, image_size, imbalance)
    optimiser = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=1e-4)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, iterations)
    history = {"loss": [], "checkpoints": [], "evaluations": [], "pos_weight": weight}
    wanted = sorted(set(checkpoints))
    seconds, queue, first = 0.0, [], 1

    def check(t: int):
        if on_checkpoint is not None and t in wanted:
            history["checkpoints"].append(t)
            history["evaluations"].append(on_checkpoint(model))

    state = resume.load(device) if resume is not None else None
    if state is None:
        check(0)
    else:  # a killed run's state: continue from its iteration
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        generator.set_state(state["generator"])
        set_random_state(state["rng"])
        first, seconds, queue, history = state["t"] + 1, state["seconds"], list(state["queue"]), state["history"]
    # disable=None: a bar on a terminal only, never in an executed notebook's page
    for t in tqdm(range(first, iterations + 1), desc="training relations", unit="it", disable=None if progress else True):
        start = time.perf_counter()
        model.train()
        while len(queue) < batch:  # shuffled passes over the scenes, so a batch holds distinct scenes
            queue += torch.randperm(len(records), generator=generator).tolist()
        chunk, queue = [records[k] for k in queue[:batch]], queue[batch:]
        if sum(len(model.candidate_pairs(r.boxes, image_size)) for r in chunk) >= 2:
            loss = batch_loss(model, chunk, image_size, weight)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            history["loss"].append(float(loss.detach()))
        # else: batch norm needs two pairs, and such a batch teaches nothing anyway; it still counts
        schedule.step()
        synchronise(device)
        seconds += time.perf_counter() - start
        check(t)  # also after a skipped batch, so every run has every checkpoint
        if resume is not None and t < iterations and resume.due():
            resume.save({"t": t, "seconds": seconds, "queue": queue, "history": history, "model": model.state_dict(),
                         "optimiser": optimiser.state_dict(), "schedule": schedule.state_dict(),
                         "generator": generator.get_state(), "rng": random_state()}, device)
    history["seconds"] = seconds
    return history


def restrict(edges: np.ndarray, pairs: set[frozenset]) -> np.ndarray:
    """The edges whose unordered pair lies in ``pairs``."""
    keep = [k for k, (a, b) in enumerate(np.asarray(edges).reshape(-1, 2).tolist()) if frozenset((a, b)) in pairs]
    return np.asarray(edges).reshape(-1, 2)[keep]


def tagged_edges(record: SceneRecord, tag: str) -> np.ndarray:
    """The ground-truth edges of ``record`` carrying a difficulty tag: ``cycles`` (in a 2-cycle),
    ``occluded_boundary`` (a third object covers part of the pair's overlap), ``small_overlap``,
    or ``related`` (every edge, the reference)."""
    tags, edges = record.tags, record.edges
    flags = {"cycles": tags.get("edge_in_two_cycle"), "small_overlap": tags.get("small_overlap"),
             "occluded_boundary": [f > 0 for f in tags.get("occluded_boundary_fraction", [])],
             "related": [True] * len(edges)}
    if tag not in flags:
        raise ValueError(f"tag must be one of {', '.join(flags)}; got {tag!r}")
    mask = np.asarray(flags[tag] if flags[tag] is not None else [], dtype=bool)
    return edges[mask] if len(mask) == len(edges) else edges[:0]


def difficulty_scores(records: Sequence[SceneRecord], predicted: Sequence[np.ndarray]) -> dict[str, dict]:
    """Scores restricted to the object pairs of tagged edges (ground-truth boxes).

    For a tag, the pairs considered are the unordered pairs ``{a, b}`` holding a tagged
    ground-truth edge; ground-truth and predicted edges are kept where their pair is one of them
    (both directions), and TP / FP / FN are counted there. Recall is the share of the pairs' true
    edges found; precision is hurt by a wrong direction (predicting ``(b, a)`` where only
    ``(a, b)`` holds). Every pair considered holds a true edge, so the trivial all-positive
    predictor's precision there is the share of directions that hold. A tag that no edge carries
    (no 2-cycle in VMRD, say) has precision, recall and F1 ``None``: undefined, not perfect."""
    out = {}
    for tag in (*DIFFICULTY_TAGS, "related"):
        tp = fp = fn = n_edges = 0
        for r, p in zip(records, predicted):
            tagged = tagged_edges(r, tag)
            pairs = {frozenset(e) for e in tagged.tolist()}
            gt = {tuple(e) for e in restrict(r.edges, pairs).tolist()}
            pr = {tuple(e) for e in restrict(p, pairs).tolist()}
            tp, fp, fn = tp + len(gt & pr), fp + len(pr - gt), fn + len(gt - pr)
            n_edges += len(tagged)
        if n_edges:
            precision = tp / (tp + fp) if tp + fp else 1.0
            recall = tp / (tp + fn)
            f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
        else:  # no pair carries the tag: nothing to score
            precision = recall = f1 = None
        out[tag] = {"tagged_edges": n_edges, "tp": tp, "fp": fp, "fn": fn,
                    "precision": precision, "recall": recall, "f1": f1}
    return out


@torch.no_grad()
def time_prediction(model: nn.Module, features: torch.Tensor, boxes: torch.Tensor, image_size: int,
                    repeats: int = 5) -> float:
    """Median seconds of one forward pass on one image (eval mode, no gradients), on the model's
    device (CUDA synchronised before each clock reading)."""
    model.eval()
    device = device_of(model)
    features, box_list = features[None].to(device=device, dtype=torch.float32), [boxes.to(device)]
    times = []
    for _ in range(repeats + 1):
        if device.type == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        model(features, box_list, image_size)
        if device.type == "cuda":
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return float(np.median(times[1:]))


def fit_power_law(n: Sequence[float], seconds: Sequence[float]) -> dict[str, float]:
    """Least squares of ``log t = log a + k log n``: ``{"a": a, "k": k}``."""
    n, t = np.asarray(n, float), np.asarray(seconds, float)
    if len(n) < 2 or np.any(n <= 0) or np.any(t <= 0):
        raise ValueError("fit_power_law needs at least two points with positive n and seconds")
    k, log_a = np.polyfit(np.log(n), np.log(t), 1)
    return {"a": float(np.exp(log_a)), "k": float(k)}
