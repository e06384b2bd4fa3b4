"""Where notebook 03's scenes come from: our simulated bins, VMRD, or a COCO-style file.

Every source gives a list of :class:`LabelledImage`: an RGB image, the objects' boxes in
continuous pixel coordinates (pixel ``k`` spans ``[k, k + 1)``, as the simulator's boxes), the
directed obstruction edges ``(tail, head)`` -- *tail must be removed before head* -- and the
objects' names. :func:`to_tensors` turns such a list into what notebook 03 trains on.

**VMRD** (Zhang et al., 2018) stores one PASCAL VOC file per image. Each ``object`` has an
``index`` and two lists of other objects' indices, ``father`` and ``children``, which together
describe VMRD's *manipulation relationship tree*: a node can be grasped only once its children
are gone, so the leaves are picked first and a child lies on (or otherwise blocks) its father
(VMRN's released loader makes ``o`` the parent of each object of its ``children`` list, and its
planner grasps a leaf among the target's descendants first).
Our reading (``reading="children_on_top"``, the default) is therefore: a child ``c`` of ``o``
gives the edge ``c -> o`` and a father ``f`` of ``o`` gives ``o -> f``. Both lists are read and
their union is kept, so an annotation that records a relation on one side only still counts.
``reading="fathers_on_top"`` reverses every edge, for anyone who reads the tree the other way.
VOC boxes are 1-based and inclusive (``xmin = 1`` is the first pixel), so ``[xmin, xmax]``
becomes ``[xmin - 1, xmax)``.

**COCO-style** files are ordinary COCO detection files (``images``, ``annotations`` with
``bbox = [x, y, w, h]``, ``categories``) with one more top-level list, ``obstructions``, of
``[tail_annotation_id, head_annotation_id]`` pairs within one image. The standard part is
indexed with ``pycocotools``; COCO boxes are already continuous, ``[x, y, x + w, y + h]``.
"""

from __future__ import annotations

import contextlib
import io
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..graphs import ObstructionGraph, as_edge_array

SOURCES = ("simulated", "vmrd", "coco")
VMRD_SPLITS = ("trainval", "test")
VMRD_READINGS = ("children_on_top", "fathers_on_top")


@dataclass
class LabelledImage:
    """One labelled image of any source.

    ``image`` is ``(H, W, 3)`` uint8 RGB; ``boxes`` ``(N, 4)`` float32 ``x1, y1, x2, y2`` in
    continuous pixels; ``edges`` ``(E, 2)`` int64, ``(tail, head)`` with tail obstructing head;
    ``names`` the N class names; ``tags`` the simulator's difficulty tags where known (else the
    2-cycle tag only, from the edges); ``physical_edges`` the lift label, ``depth`` the ``(H, W)``
    depth in metres and ``visible_pixels`` each object's visible pixel count (simulator only).
    """

    image: np.ndarray
    boxes: np.ndarray
    edges: np.ndarray
    names: tuple[str, ...]
    image_id: str
    tags: dict = field(default_factory=dict)
    physical_edges: np.ndarray | None = None
    depth: np.ndarray | None = None
    visible_pixels: np.ndarray | None = None

    def __post_init__(self):
        self.boxes = np.asarray(self.boxes, np.float32).reshape(-1, 4)
        edges = np.asarray(self.edges, np.int64).reshape(-1, 2)
        if len(as_edge_array(edges, len(self.boxes))) != len(edges):  # validates; the order is kept (tags follow it)
            raise ValueError(f"image {self.image_id}: an edge is listed twice")
        self.edges = edges
        self.names = tuple(self.names)
        if not self.tags:
            self.tags = cycle_tags(self.edges, len(self.boxes))


def cycle_tags(edges: np.ndarray, n: int) -> dict:
    """The difficulty tags that follow from the edges alone: the 2-cycles, and for each edge (in
    the order given) whether it lies in one."""
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    edge_set = set(map(tuple, edges.tolist()))
    return {"two_cycle_pairs": [list(p) for p in ObstructionGraph(n, edges).two_cycles()],
            "edge_in_two_cycle": [bool((j, i) in edge_set) for i, j in edges.tolist()]}


# --------------------------------------------------------------------------- VMRD

def _read_image(path: Path) -> np.ndarray:
    import cv2

    if not path.is_file():
        raise ValueError(f"image file {path} is missing")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"image file {path} could not be decoded")
    return np.ascontiguousarray(bgr[:, :, ::-1])


def _number(node: ET.Element | None, tag: str, path: Path) -> float:
    child = None if node is None else node.find(tag)
    try:
        return float(child.text)
    except (AttributeError, TypeError, ValueError):
        raise ValueError(f"{path}: an object has no numeric <{tag}>") from None


def _indices(obj: ET.Element, tag: str, path: Path) -> list[int]:
    holder = obj.find(tag)
    if holder is None:
        return []
    try:
        return [int(num.text) for num in holder.findall("num")]
    except (TypeError, ValueError):
        raise ValueError(f"{path}: <{tag}> holds a <num> that is not an integer") from None


def parse_vmrd_annotation(path: str | Path, reading: str = "children_on_top") -> dict:
    """One VMRD annotation file: ``boxes``, ``edges``, ``names`` and ``filename`` (see the
    module's doc for the reading of ``father`` / ``children``)."""
    path = Path(path)
    if reading not in VMRD_READINGS:
        raise ValueError(f"reading must be one of {', '.join(VMRD_READINGS)}; got {reading!r}")
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as error:
        raise ValueError(f"{path} is not a readable VOC annotation: {error}") from None
    objects = root.findall("object")
    boxes, names, index, fathers, children = [], [], [], [], []
    for obj in objects:
        box = obj.find("bndbox")
        xmin, ymin, xmax, ymax = (_number(box, t, path) for t in ("xmin", "ymin", "xmax", "ymax"))
        if not (xmin <= xmax and ymin <= ymax):
            raise ValueError(f"{path}: a box has xmin > xmax or ymin > ymax")
        boxes.append([xmin - 1, ymin - 1, xmax, ymax])  # 1-based inclusive -> continuous
        names.append((obj.findtext("name") or "").strip())
        k = _number(obj, "index", path)
        if k != int(k):
            raise ValueError(f"{path}: an object's <index> {k:g} is not an integer")
        index.append(int(k))
        fathers.append(_indices(obj, "father", path))
        children.append(_indices(obj, "children", path))
    if len(set(index)) != len(index):
        raise ValueError(f"{path}: two objects share an <index>")
    position = {k: p for p, k in enumerate(index)}
    edges = set()
    for p, (own_fathers, own_children) in enumerate(zip(fathers, children)):
        both = set(own_fathers) & set(own_children)
        if both:
            raise ValueError(f"{path}: object {index[p]} lists {sorted(both)[0]} as both father and child")
        for other, on_top in [(f, True) for f in own_fathers] + [(c, False) for c in own_children]:
            if other not in position:
                raise ValueError(f"{path}: object {index[p]} refers to index {other}, which no object has")
            q = position[other]
            if q == p:
                raise ValueError(f"{path}: object {index[p]} lists itself as father or child")
            # on_top: p is a child of q, so p lies on q and obstructs it
            edges.add((p, q) if on_top else (q, p))
    mutual = [(a, b) for a, b in edges if (b, a) in edges]
    if mutual:  # a tree of fathers and children holds no 2-cycle
        a, b = mutual[0]
        raise ValueError(f"{path}: objects {index[a]} and {index[b]} are each other's father")
    if reading == "fathers_on_top":
        edges = {(b, a) for a, b in edges}
    filename = (root.findtext("filename") or "").strip()
    return {"boxes": np.asarray(boxes, np.float32).reshape(-1, 4), "edges": sorted(edges),
            "names": names, "filename": filename}


def vmrd_split_ids(root: str | Path, split: str) -> list[str]:
    """The image ids of one split file of a VMRD tree, in its order (duplicates refused)."""
    if split not in VMRD_SPLITS:
        raise ValueError(f"split must be one of {', '.join(VMRD_SPLITS)}; got {split!r}")
    split_file = Path(root) / "ImageSets" / "Main" / f"{split}.txt"
    if not split_file.is_file():
        raise ValueError(f"{root} is not a VMRD folder: ImageSets/Main/{split}.txt is missing")
    ids = [line.strip() for line in split_file.read_text().splitlines() if line.strip()]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{split_file} lists an image twice")
    return ids


def load_vmrd(root: str | Path, split: str = "trainval", reading: str = "children_on_top",
              limit: int | None = None, skipped: list | None = None) -> list[LabelledImage]:
    """The images of one split of a VMRD tree (``Annotations/*.xml``, ``JPEGImages/*.jpg``,
    ``ImageSets/Main/{trainval,test}.txt``), in the order of the split file; the first ``limit``
    only, when given (the others are not read). An annotation that cannot be read or contradicts itself raises a
    ``ValueError`` naming its file, unless a list is given as ``skipped``: then the image is left
    out and ``(image_id, reason)`` appended to it (the thesis removed up to 18 such images)."""
    if split not in VMRD_SPLITS:
        raise ValueError(f"split must be one of {', '.join(VMRD_SPLITS)}; got {split!r}")
    root = Path(root)
    split_file = root / "ImageSets" / "Main" / f"{split}.txt"
    for needed in (root / "Annotations", root / "JPEGImages", split_file):
        if not needed.exists():
            raise ValueError(f"{root} is not a VMRD folder: {needed.relative_to(root)} is missing")
    ids = vmrd_split_ids(root, split)[:limit]
    records = []
    for image_id in ids:
        try:
            ann = parse_vmrd_annotation(root / "Annotations" / f"{image_id}.xml", reading)
        except ValueError as error:
            if skipped is None:
                raise
            skipped.append((image_id, str(error)))
            continue
        image_path = root / "JPEGImages" / (ann["filename"] or f"{image_id}.jpg")
        if not image_path.is_file():
            image_path = root / "JPEGImages" / f"{image_id}.jpg"
        records.append(LabelledImage(_read_image(image_path), ann["boxes"], ann["edges"], ann["names"], image_id))
    return records


# --------------------------------------------------------------------------- COCO-style

def _coco_index(data: dict):
    from pycocotools.coco import COCO

    coco = COCO()
    coco.dataset = data
    with contextlib.redirect_stdout(io.StringIO()):  # pycocotools prints its progress
        coco.createIndex()
    return coco


def _coco_problem(data) -> str | None:
    """What makes ``data`` not a COCO-style file with obstructions (None when nothing does)."""
    if not isinstance(data, dict):
        return "the top level is not an object"
    missing = [k for k in ("images", "annotations", "categories", "obstructions") if k not in data]
    if missing:
        return (f"no {', '.join(missing)}" + ("; a plain COCO file has no obstruction labels: add an "
                                             "\"obstructions\" list (an empty one means no edges)" if missing == ["obstructions"] else ""))
    if not all(isinstance(data[k], list) for k in ("images", "annotations", "categories", "obstructions")):
        return "images, annotations, categories and obstructions must be lists"
    ids = lambda items: [x.get("id") if isinstance(x, dict) else None for x in items]
    for key in ("images", "annotations", "categories"):
        values = ids(data[key])
        if any(not isinstance(v, int) or isinstance(v, bool) for v in values):
            return f"every entry of {key} needs an integer id"
        if len(set(values)) != len(values):
            return f"two entries of {key} share an id"
    images, categories = set(ids(data["images"])), set(ids(data["categories"]))
    for image in data["images"]:
        if not isinstance(image.get("file_name"), str):
            return f"image {image['id']} has no file_name"
        if any(not isinstance(image.get(k, 0), int) for k in ("width", "height")):
            return f"image {image['id']} has a width or height that is not an integer"
    for a in data["annotations"]:
        if a.get("image_id") not in images:
            return f"annotation {a['id']} belongs to image {a.get('image_id')!r}, which images does not list"
        if a.get("category_id") not in categories:
            return f"annotation {a['id']} has category {a.get('category_id')!r}, which categories does not list"
        bbox = a.get("bbox")
        if not (isinstance(bbox, list) and len(bbox) == 4 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in bbox)
                and bbox[2] >= 0 and bbox[3] >= 0):
            return f"annotation {a['id']} has no bbox [x, y, w, h] of numbers with w, h >= 0"
    anns = {a["id"]: a for a in data["annotations"]}
    seen = set()
    for pair in data["obstructions"]:
        if not (isinstance(pair, list) and len(pair) == 2 and all(p in anns for p in pair)):
            return f"obstruction {pair!r} is not a pair of annotation ids of this file"
        if pair[0] == pair[1]:
            return f"obstruction {pair!r} is a self-loop: an object cannot obstruct itself"
        if anns[pair[0]]["image_id"] != anns[pair[1]]["image_id"]:
            return f"obstruction {pair!r} joins annotations of two images"
        if tuple(pair) in seen:
            return f"obstruction {pair!r} is listed twice"
        seen.add(tuple(pair))
    return None


def read_coco_file(path: str | Path) -> dict:
    """The parsed and validated content of a COCO-style file (``ValueError`` naming the file)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path} is not a readable JSON file: {error}") from None
    problem = _coco_problem(data)
    if problem:
        raise ValueError(f"{path} is not a COCO-style file with obstructions: {problem}")
    return data


def load_coco(path: str | Path, image_root: str | Path | None = None) -> list[LabelledImage]:
    """The images of a COCO-style file with an ``obstructions`` list (see the module's doc),
    sorted by image id. Image files are read from ``image_root`` (default: the file's folder)."""
    path = Path(path)
    coco = _coco_index(read_coco_file(path))
    folder = Path(image_root) if image_root is not None else path.parent
    by_image: dict[int, list] = {}
    for tail, head in coco.dataset["obstructions"]:
        by_image.setdefault(coco.anns[tail]["image_id"], []).append((tail, head))
    records = []
    for image_id in sorted(coco.imgs):
        info = coco.imgs[image_id]
        anns = sorted(coco.loadAnns(coco.getAnnIds(imgIds=[image_id])), key=lambda a: a["id"])
        position = {a["id"]: p for p, a in enumerate(anns)}
        boxes = [[x, y, x + w, y + h] for x, y, w, h in (map(float, a["bbox"]) for a in anns)]
        names = [coco.cats[a["category_id"]].get("name", "") for a in anns]
        edges = sorted((position[t], position[h]) for t, h in by_image.get(image_id, []))
        image = _read_image(folder / info["file_name"])
        declared = (info.get("height", image.shape[0]), info.get("width", image.shape[1]))
        if image.shape[:2] != declared:
            raise ValueError(f"{path}: image {info['file_name']} is {image.shape[1]} x {image.shape[0]}, "
                             f"not {declared[1]} x {declared[0]} as declared")
        records.append(LabelledImage(image, boxes, edges, names, str(image_id)))
    return records


def write_coco(records: Sequence[LabelledImage], path: str | Path) -> Path:
    """Write ``records`` as a COCO-style file with ``obstructions`` (images as PNG files in an
    ``images/`` folder beside it), so that :func:`load_coco` reads back the same images, boxes,
    edges and names (the simulator's tags, lift label and image ids are not written)."""
    import cv2

    from ..results import atomic_write_text

    path = Path(path)
    (path.parent / "images").mkdir(parents=True, exist_ok=True)
    names = sorted({n for r in records for n in r.names})
    category = {n: k + 1 for k, n in enumerate(names)}
    images, annotations, obstructions = [], [], []
    next_ann = 1
    for image_id, r in enumerate(records, start=1):
        file_name = f"images/{image_id:06d}.png"
        if not cv2.imwrite(str(path.parent / file_name), np.ascontiguousarray(r.image[:, :, ::-1])):
            raise ValueError(f"could not write {path.parent / file_name}")
        h, w = r.image.shape[:2]
        images.append({"id": image_id, "file_name": file_name, "width": int(w), "height": int(h)})
        ids = list(range(next_ann, next_ann + len(r.boxes)))
        next_ann += len(r.boxes)
        for ann_id, box, name in zip(ids, r.boxes.astype(np.float64), r.names):
            x1, y1, x2, y2 = box.tolist()
            annotations.append({"id": ann_id, "image_id": image_id, "category_id": category[name],
                                "bbox": [x1, y1, x2 - x1, y2 - y1], "area": (x2 - x1) * (y2 - y1), "iscrowd": 0})
        obstructions += [[ids[a], ids[b]] for a, b in r.edges.tolist()]
    data = {"images": images, "annotations": annotations,
            "categories": [{"id": k, "name": n} for n, k in category.items()], "obstructions": obstructions}
    return atomic_write_text(path, json.dumps(data, indent=1) + "\n")


# --------------------------------------------------------------------------- simulated

def load_simulated(root, family: str, n_scenes: int, image_size: int, seed: int, workers: int,
                   physical: bool = False) -> list[LabelledImage]:
    """Our simulated scenes of ``family`` (notebook 02's data set, made if missing)."""
    from .sim.dataset import BinSceneDataset, generate_dataset
    from .sim.scenes import SceneConfig

    config = SceneConfig(family=family, image_size=image_size, physical=physical)
    folder = generate_dataset(root, n_scenes, seed=seed, config=config, workers=workers)
    data = BinSceneDataset(folder, n_scenes)
    records = []
    for k in range(n_scenes):
        a = data.scene_arrays(k)
        records.append(LabelledImage(a["rgb"], a["boxes"], a["edges"], a["kinds"], f"{family}-{a['seed']}",
                                     a["tags"], a["physical_edges"], a["depth"],
                                     a["visible_masks"].reshape(len(a["boxes"]), -1).sum(1)))
    return records


# --------------------------------------------------------------------------- the notebook's view

def prepare_run(params: dict) -> dict:
    """Notebook 03's ``Chapter.prepare``: its data source and root checked before any work (the root
    kept as an absolute path); a real source is the one "family", its ablation runs on it, and its
    run is the notebook's variant (``03_relationship_models-vmrd``). Returns the keywords of
    :class:`thesislib.results.Run`."""
    root = check_source(params["data_source"], params["data_root"])
    params["data_root"] = None if root is None else str(root)
    if params["data_source"] == "simulated":
        return {}
    params.update(families=params["data_source"], ablation_family=params["data_source"])
    return {"variant": params["data_source"], "implied": ("families", "ablation_family")}


def check_source(data_source: str, data_root: str | None) -> Path | None:
    """Validate notebook 03's ``data_source`` and ``data_root`` before any work; return the root
    (``None`` for the simulator, which needs none)."""
    if data_source not in SOURCES:
        raise ValueError(f"data_source must be one of {', '.join(SOURCES)}; got {data_source!r}")
    if data_source == "simulated":
        return None
    expected = ("a VMRD folder holding Annotations/, JPEGImages/ and ImageSets/Main/{trainval,test}.txt"
                if data_source == "vmrd" else "a COCO-style JSON file with an obstructions list")
    if not isinstance(data_root, str) or not data_root:
        raise ValueError(f"data_root must be {expected} when data_source is {data_source!r}; got {data_root!r}")
    from ..results import from_repo_root

    root = from_repo_root(Path(data_root).expanduser())  # a relative root is taken from the repository root
    if data_source == "vmrd":
        needed = [root / "Annotations", root / "JPEGImages"] + [root / "ImageSets" / "Main" / f"{s}.txt" for s in VMRD_SPLITS]
        absent = [str(p.relative_to(root)) for p in needed if not p.exists()]
        if absent:
            raise ValueError(f"data_root must be {expected}; {root} lacks {', '.join(absent)}")
    elif not root.is_file():
        raise ValueError(f"data_root must be {expected}; {root} is not a file")
    else:
        try:
            read_coco_file(root)
        except ValueError as error:
            raise ValueError(f"data_root must be {expected}: {error}") from None
    return root


def real_splits(data_source: str, root: Path, n_train: int, n_val: int, n_test: int):
    """Training, validation and test images of a real source, at most ``n_train``, ``n_val`` and
    ``n_test`` of each (only those are read), and the images left out as ``(image_id, reason)``.

    VMRD: its own ``trainval`` split trains; its ``test`` split is held out, the first images
    validating (thresholds are chosen there) and the next ones testing, skipping annotations that
    contradict themselves. A COCO-style file: the last images (by id) are held out the same way and
    the ones before them train. Each of the three splits gets at least one image, or
    ``ValueError``."""
    skipped: list = []
    if data_source == "vmrd":
        overlap = set(vmrd_split_ids(root, "trainval")) & set(vmrd_split_ids(root, "test"))
        if overlap:
            raise ValueError(f"{root}: image {sorted(overlap)[0]} is in both trainval and test")
        train = load_vmrd(root, "trainval", limit=n_train, skipped=skipped)
        held_out = load_vmrd(root, "test", limit=n_val + n_test, skipped=skipped)
    elif data_source == "coco":
        records = load_coco(root)
        if len(records) < 3:
            raise ValueError(f"{root} holds {len(records)} image(s); training, validation and test need at least 3")
        k = min(n_val + n_test, len(records) - 1)
        train, held_out = records[:-k][:n_train], records[-k:]
    else:
        raise ValueError(f"data_source must be vmrd or coco for real_splits; got {data_source!r}")
    k_val = min(n_val, len(held_out) - 1)
    val, test = held_out[:k_val], held_out[k_val:][:n_test]
    if not train or not val or not test:
        raise ValueError(f"{root}: training, validation and test need at least one image each "
                         f"(found {len(train)}, {len(val)} and {len(test)})")
    return train, val, test, skipped


def letterbox(image: np.ndarray, boxes: np.ndarray, size: int, nearest: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Resize ``image`` (``(H, W, C)`` or ``(H, W)``) so its longer side is ``size`` (aspect kept),
    pad it to ``size`` x ``size`` at the bottom and right with zeros, and scale ``boxes``
    alongside. ``nearest`` resamples without mixing pixels (for depth maps)."""
    import cv2

    h, w = image.shape[:2]
    scale = size / max(h, w)
    new_w, new_h = max(1, round(w * scale)), max(1, round(h * scale))
    if (new_w, new_h) != (w, h):
        shrink = new_w < w or new_h < h
        mode = cv2.INTER_NEAREST if nearest else cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
        image = cv2.resize(image, (new_w, new_h), interpolation=mode)
    out = np.zeros((size, size) + image.shape[2:], image.dtype)
    out[:new_h, :new_w] = image
    factors = np.array([new_w / w, new_h / h, new_w / w, new_h / h], np.float32)
    return out, (np.asarray(boxes, np.float32) * factors).astype(np.float32)


def to_tensors(records: Sequence[LabelledImage], image_size: int, depth: bool = False):
    """Images ``(N, C, S, S)`` as uint8 (letterboxed to ``image_size``; ``C`` is 3, or 4 with
    ``depth``: the depth map as :func:`~thesislib.binpicking.detection.detector.depth_channel` makes it,
    quantised to 0-255) and one label dict per image (``boxes``, ``edges``, ``tags``,
    ``physical_edges``, ``names``, ``image_id``, ``visible_pixels`` scaled to the new size or
    ``None``), as notebook 03 consumes them. uint8 keeps a quarter of float32's memory; the
    detector converts each batch."""
    import torch

    from .detection.detector import depth_channel

    images = torch.empty(len(records), 4 if depth else 3, image_size, image_size, dtype=torch.uint8)
    labels = []
    for k, r in enumerate(records):
        image, boxes = letterbox(r.image, r.boxes, image_size)
        images[k, :3] = torch.from_numpy(image).permute(2, 0, 1)
        if depth:
            if r.depth is None:
                raise ValueError(f"image {r.image_id} has no depth map; depth=True needs the simulator's scenes")
            d, _ = letterbox(np.where(np.isfinite(r.depth), r.depth, np.inf).astype(np.float32), r.boxes, image_size, nearest=True)
            d[d == 0] = np.inf  # the padding holds no surface
            images[k, 3] = (depth_channel(d) * 255).round().to(torch.uint8)
        scale = image_size / max(r.image.shape[:2])  # letterbox's factor: areas scale by its square
        visible = None if r.visible_pixels is None else np.asarray(r.visible_pixels, np.float64) * scale ** 2
        labels.append({"boxes": boxes, "edges": r.edges, "tags": r.tags, "physical_edges": r.physical_edges,
                       "names": r.names, "image_id": r.image_id, "visible_pixels": visible})
    return images, labels
