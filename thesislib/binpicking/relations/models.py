"""The two relationship-prediction modules of the thesis's Chapter 3, on a shared feature map.

Both take the backbone's feature map of a batch of images and, per image, the boxes of its objects,
and return, per image, the ordered pairs ``(a, b)`` they score and one logit each for "a obstructs
b". Pairs that a module does not score are "not obstructing".

- :class:`VmrnBaseline` (Section 3.3): VMRN's object-pairing pooling -- crops of the map for box
  a, box b and their union box -- then a classifier of the *directed* pair, every ordered pair
  scored (the thesis's change from VMRN's three classes on unordered pairs).
- :class:`GraphNetwork` (Section 3.4): GN blocks over vertices (objects) and the candidate edges
  whose edge box is defined. The edge box is ``B∩m`` (or the union box, for the ablation). Each
  vertex and edge has a vector attribute (box-coordinate embedding) and a map attribute (a crop of
  the feature map). A global map is updated once by three convolutions. Middle blocks follow the
  thesis's update equations (crop of the two vertices' maps, their difference, the extended global
  and vector terms; vertex maps averaging the crops of incoming edges' maps). A final block
  flattens each edge's map into fully connected layers.

Choices the thesis leaves open, made here and stated in the book: the width of the maps after the
first block (``width``, the thesis keeps 256; a 1x1 convolution reduces to it), 3x3 convolutions
in the middle blocks, two middle blocks (the last one's vector and vertex updates are left out:
the final block reads only the edges' maps, so they would feed nothing), the global map pooled to 4 x 4 before its linear maps, and
``N_v`` taken as *all* incoming candidate edges (the thesis's ``N_v`` uses the positive edges,
which are unknown at prediction time).
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from ...arguments import integer, number
from .pair_boxes import crop_to_box, intersection_margin_boxes, union_boxes
from ..detection.roi_align import roi_align_single

EDGE_BOXES = ("intersection", "union")
PAIR_SETS = ("intersection", "all")


def ordered_pairs(n: int, device=None) -> torch.Tensor:
    """All ``n (n - 1)`` ordered pairs ``(a, b)``, ``a != b``, as an ``(n (n - 1), 2)`` tensor."""
    a, b = torch.meshgrid(torch.arange(n, device=device), torch.arange(n, device=device), indexing="ij")
    keep = a != b
    return torch.stack([a[keep], b[keep]], dim=1)


def _rois(boxes: Sequence[torch.Tensor]) -> torch.Tensor:
    """torchvision's ``(K, 5)`` RoI format: image index, then the box."""
    return torch.cat([torch.cat([torch.full((len(b), 1), float(k), dtype=b.dtype, device=b.device), b], 1)
                      for k, b in enumerate(boxes)]) if len(boxes) else torch.zeros(0, 5)


def _check_inputs(features: torch.Tensor, boxes: Sequence[torch.Tensor], image_size: int) -> float:
    if features.ndim != 4:
        raise ValueError(f"features must be (B, C, h, w), got {tuple(features.shape)}")
    if len(boxes) != len(features):
        raise ValueError(f"boxes must hold one (N, 4) tensor per image: {len(boxes)} for {len(features)} images")
    integer("image_size", image_size, low=1)
    return features.shape[-1] / image_size  # roi_align's spatial scale


def _crop_1x1(conv: nn.Conv2d, features: torch.Tensor, boxes: Sequence[torch.Tensor], size: int,
              scale: float) -> torch.Tensor:
    """``conv`` (1x1) of the RoI-align crops of ``boxes``, computed as the crops of ``conv`` applied
    to the whole map: the same numbers (bilinear sampling and averaging are affine combinations
    with weights summing to one, which commute with a 1x1 convolution inside the image), with the
    crops taken from ``conv.out_channels`` channels instead of ``in_channels``. The crops are
    torchvision's ``roi_align`` (aligned, one sample per cell) computed by
    :func:`~thesislib.binpicking.detection.roi_align.roi_align_single`, whose backward pass is faster on the CPU."""
    return roi_align_single(conv(features), _rois(boxes), size, scale, aligned=True)


def _conv_bn(cin: int, cout: int, kernel: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, kernel // 2), nn.ReLU(), nn.BatchNorm2d(cout))


class VmrnBaseline(nn.Module):
    """Object-pairing pooling (crops of a, b and their union) and a binary directed classifier.

    Each of the three crops (``crop`` x ``crop``, VMRN's 7) has its own two convolution layers; the
    three results are flattened, concatenated in the order (a, b, union) -- which is what tells
    ``(a, b)`` from ``(b, a)`` -- and classified by two fully connected layers.
    """

    def __init__(self, in_channels: int = 256, width: int = 32, crop: int = 7, hidden: int = 256):
        super().__init__()
        self.crop = crop
        self.reduce = nn.ModuleList(nn.Conv2d(in_channels, width, 1) for _ in range(3))
        self.branches = nn.ModuleList(nn.Sequential(nn.ReLU(), nn.BatchNorm2d(width), _conv_bn(width, width, 3))
                                      for _ in range(3))
        self.classifier = nn.Sequential(nn.Flatten(), nn.Linear(3 * width * crop * crop, hidden), nn.ReLU(),
                                        nn.BatchNorm1d(hidden), nn.Linear(hidden, 1))

    def candidate_pairs(self, boxes: torch.Tensor, image_size: int) -> torch.Tensor:
        return ordered_pairs(len(boxes), boxes.device)

    def forward(self, features: torch.Tensor, boxes: Sequence[torch.Tensor], image_size: int):
        scale = _check_inputs(features, boxes, image_size)
        pairs = [self.candidate_pairs(b, image_size) for b in boxes]
        offsets = torch.tensor([0] + [len(b) for b in boxes], device=features.device).cumsum(0)
        if sum(len(p) for p in pairs) == 0:
            return [(p, features.new_zeros(0)) for p in pairs]
        crops = lambda k, bxs: self.branches[k](_crop_1x1(self.reduce[k], features, bxs, self.crop, scale))
        vertex_a, vertex_b = crops(0, list(boxes)), crops(1, list(boxes))
        unions = crops(2, [union_boxes(b[p[:, 0]], b[p[:, 1]]) for b, p in zip(boxes, pairs)])
        ia = torch.cat([p[:, 0] + offsets[k] for k, p in enumerate(pairs)])
        ib = torch.cat([p[:, 1] + offsets[k] for k, p in enumerate(pairs)])
        x = torch.cat([vertex_a[ia], vertex_b[ib], unions], dim=1)
        logits = self.classifier(x).squeeze(1)
        return list(zip(pairs, logits.split([len(p) for p in pairs])))


class GraphNetwork(nn.Module):
    """The graph network of Section 3.4 (see the module's doc for the choices it makes).

    ``edge_box``: ``"intersection"`` (``B∩m`` with ``margin`` pixels) or ``"union"`` (the union
    box). ``pairs``: which ordered pairs are scored, ``"intersection"`` (those whose ``B∩m`` is
    defined; the default with ``B∩m``) or ``"all"`` (the default with the union box). The ablation
    gives the union-box variants the ``B∩m`` pairs, so that the edge box is the only change. ``embeddings``: the vector
    attributes (box coordinates scaled to [0, 1], then fully connected layers) on or off.
    ``message_passing``: the crops of the vertices' maps in the edge update and the edge-to-vertex
    aggregation ``ρ_e→v`` on or off.
    """

    def __init__(self, in_channels: int = 256, width: int = 32, vec: int = 32, crop: int = 14, blocks: int = 2,
                 hidden: int = 256, margin: float = 4.0, edge_box: str = "intersection",
                 embeddings: bool = True, message_passing: bool = True, pairs: str | None = None):
        super().__init__()
        if edge_box not in EDGE_BOXES:
            raise ValueError(f"edge_box must be one of {', '.join(EDGE_BOXES)}; got {edge_box!r}")
        pairs = pairs if pairs is not None else ("intersection" if edge_box == "intersection" else "all")
        if pairs not in PAIR_SETS:
            raise ValueError(f"pairs must be one of {', '.join(PAIR_SETS)}; got {pairs!r}")
        if edge_box == "intersection" and pairs == "all":
            raise ValueError("pairs='all' needs edge_box='union': B∩m is undefined for pairs too far apart")
        self.pairs = pairs
        integer("blocks", blocks, low=1, unit="(middle GN blocks)")
        number("margin", margin, low=0, unit="of pixels")
        self.crop, self.margin, self.edge_box = crop, float(margin), edge_box
        self.embeddings, self.message_passing = bool(embeddings), bool(message_passing)
        pooled = width * 16
        # block 1 (the 1x1 convolutions are applied to the whole map before cropping; see _crop_1x1)
        self.edge_map1 = nn.Conv2d(in_channels, width, 1)
        self.edge_map1_bn = nn.BatchNorm2d(width)
        if self.message_passing:  # without it, vertex maps reach no edge
            self.vertex_map1 = nn.Conv2d(in_channels, width, 1)
            self.vertex_map1_bn = nn.BatchNorm2d(width)
        self.global_map = nn.Sequential(_conv_bn(in_channels, width, 3, 2), _conv_bn(width, width, 3, 2),
                                        _conv_bn(width, width, 3, 2), nn.AdaptiveAvgPool2d(4), nn.Flatten())
        if self.embeddings:
            self.edge_vec1 = nn.Sequential(nn.Linear(4, vec), nn.ReLU(), nn.BatchNorm1d(vec))
            self.vertex_vec1 = nn.Sequential(nn.Linear(4, vec), nn.ReLU(), nn.BatchNorm1d(vec))
        # middle blocks
        cin = 2 * width if self.message_passing else width
        self.edge_conv = nn.ModuleList(nn.Conv2d(cin, width, 3, padding=1) for _ in range(blocks))
        self.edge_global = nn.ModuleList(nn.Linear(pooled, width) for _ in range(blocks))
        self.edge_bn = nn.ModuleList(nn.BatchNorm2d(width) for _ in range(blocks))
        if self.embeddings:
            self.edge_vec = nn.ModuleList(nn.Sequential(nn.Linear(3 * vec, vec), nn.ReLU(), nn.BatchNorm1d(vec),
                                                        nn.Linear(vec, vec), nn.BatchNorm1d(vec))
                                          for _ in range(blocks - 1))
            self.edge_from_vec = nn.ModuleList(nn.Linear(vec, width) for _ in range(blocks))
            self.vertex_vec = nn.ModuleList(nn.Sequential(nn.Linear(vec, vec), nn.ReLU(), nn.BatchNorm1d(vec))
                                            for _ in range(max(0, blocks - 2)))
        if self.message_passing:  # the last middle block's vertex update would feed nothing
            self.vertex_conv = nn.ModuleList(nn.Conv2d(2 * width, width, 3, padding=1) for _ in range(blocks - 1))
            self.vertex_global = nn.ModuleList(nn.Linear(pooled, width) for _ in range(blocks - 1))
            self.vertex_bn = nn.ModuleList(nn.BatchNorm2d(width) for _ in range(blocks - 1))
        # final block
        self.classifier = nn.Sequential(nn.Flatten(), nn.Linear(width * crop * crop, hidden), nn.ReLU(),
                                        nn.BatchNorm1d(hidden), nn.Linear(hidden, 1))

    def edge_boxes(self, boxes: torch.Tensor, pairs: torch.Tensor, image_size: int):
        """Edge boxes of ``pairs`` and whether each is defined."""
        a, b = boxes[pairs[:, 0]], boxes[pairs[:, 1]]
        if self.edge_box == "union":
            return union_boxes(a, b), torch.ones(len(pairs), dtype=torch.bool, device=boxes.device)
        return intersection_margin_boxes(a, b, self.margin, image_size)

    def candidate_pairs(self, boxes: torch.Tensor, image_size: int) -> torch.Tensor:
        """The ordered pairs this model scores: all of them, or those whose ``B∩m`` is defined."""
        pairs = ordered_pairs(len(boxes), boxes.device)
        if self.pairs == "all":
            return pairs
        return pairs[intersection_margin_boxes(boxes[pairs[:, 0]], boxes[pairs[:, 1]], self.margin, image_size)[1]]

    def forward(self, features: torch.Tensor, boxes: Sequence[torch.Tensor], image_size: int):
        scale = _check_inputs(features, boxes, image_size)
        pairs = [self.candidate_pairs(b, image_size) for b in boxes]
        sizes = [len(p) for p in pairs]
        if sum(sizes) == 0:
            return [(p, features.new_zeros(0)) for p in pairs]
        offsets = torch.tensor([0] + [len(b) for b in boxes], device=features.device).cumsum(0)
        v_box = torch.cat(list(boxes))
        e_box = torch.cat([self.edge_boxes(b, p, image_size)[0] for b, p in zip(boxes, pairs)])
        src = torch.cat([p[:, 0] + offsets[k] for k, p in enumerate(pairs)])
        dst = torch.cat([p[:, 1] + offsets[k] for k, p in enumerate(pairs)])
        e_image = torch.repeat_interleave(torch.arange(len(boxes), device=features.device),
                                          torch.tensor(sizes, device=features.device))
        v_image = torch.repeat_interleave(torch.arange(len(boxes), device=features.device),
                                          torch.tensor([len(b) for b in boxes], device=features.device))
        # block 1
        g = self.global_map(features)
        e_map = self.edge_map1_bn(torch.relu(_crop_1x1(self.edge_map1, features, e_box.split(sizes), self.crop, scale)))
        v_map = (self.vertex_map1_bn(torch.relu(_crop_1x1(self.vertex_map1, features, list(boxes), self.crop, scale)))
                 if self.message_passing else None)
        if self.embeddings:
            e_vec = self.edge_vec1(e_box / image_size)
            v_vec = self.vertex_vec1(v_box / image_size)
        incoming = torch.zeros(len(v_box), device=features.device).index_add_(
            0, dst, torch.ones(len(dst), device=features.device)).clamp_min(1)
        # middle blocks
        last = len(self.edge_conv) - 1
        for i in range(last + 1):
            if self.message_passing:
                diff = crop_to_box(v_map[src], v_box[src], e_box) - crop_to_box(v_map[dst], v_box[dst], e_box)
                x = self.edge_conv[i](torch.cat([e_map, diff], dim=1))
            else:
                x = self.edge_conv[i](e_map)
            x = x + self.edge_global[i](g)[e_image][:, :, None, None]
            if self.embeddings:
                x = x + self.edge_from_vec[i](e_vec)[:, :, None, None]
                if i < last:
                    e_vec = self.edge_vec[i](torch.cat([e_vec, v_vec[src], v_vec[dst]], dim=1))
                if i < last - 1:
                    v_vec = self.vertex_vec[i](v_vec)
            e_map = self.edge_bn[i](torch.relu(x))
            if self.message_passing and i < last:
                gathered = crop_to_box(e_map, e_box, v_box[dst])
                aggregated = torch.zeros_like(v_map).index_add_(0, dst, gathered) / incoming[:, None, None, None]
                y = self.vertex_conv[i](torch.cat([v_map, aggregated], dim=1))
                y = y + self.vertex_global[i](g)[v_image][:, :, None, None]
                v_map = self.vertex_bn[i](torch.relu(y))
        logits = self.classifier(e_map).squeeze(1)
        return list(zip(pairs, logits.split(sizes)))


def pair_targets(pairs: torch.Tensor, edges: torch.Tensor | Sequence, n: int) -> torch.Tensor:
    """1.0 where ``(a, b)`` of ``pairs`` is an edge of ``edges`` (an ``(E, 2)`` array), else 0.0."""
    adjacency = torch.zeros(n, n, device=pairs.device)
    edges = torch.as_tensor(edges, dtype=torch.long, device=pairs.device).reshape(-1, 2)
    if len(edges):
        adjacency[edges[:, 0], edges[:, 1]] = 1.0
    return adjacency[pairs[:, 0], pairs[:, 1]] if len(pairs) else torch.zeros(0, device=pairs.device)

