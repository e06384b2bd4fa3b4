"""Tiny real-data fixtures written by hand: a VMRD tree and a COCO-style file with obstructions.

The expected edges are written next to each scene in our direction (tail must be removed before
head), so the tests check the loaders' reading of VMRD's father / children lists and of COCO's
boxes against what a person reads off the annotation.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

# Each VMRD object: (index, name, (xmin, ymin, xmax, ymax) 1-based inclusive, fathers, children).
VMRD_IMAGES = {
    # a chain: the pen lies on the book, which lies on the notebook; both sides of each relation listed
    "000001": {"size": (96, 128), "objects": [
        (1, "pen", (11, 11, 40, 30), [2], []),
        (2, "book", (21, 21, 80, 60), [3], [1]),
        (3, "notebook", (5, 5, 120, 90), [], [2])],
        "edges": [(0, 1), (1, 2)]},
    # a fork with indices 4, 7, 9: two objects on one box, recorded on the box's side only
    "000002": {"size": (80, 120), "objects": [
        (4, "box", (10, 10, 110, 70), [], [7, 9]),
        (7, "apple", (20, 20, 45, 45), [], []),
        (9, "banana", (60, 30, 100, 60), [], [])],
        "edges": [(1, 0), (2, 0)]},
    # an object with two fathers: the tray lies across the plate and the cup
    "000003": {"size": (100, 100), "objects": [
        (1, "plate", (5, 40, 45, 95), [], [3]),
        (2, "cup", (55, 40, 95, 95), [], []),
        (3, "tray", (10, 10, 90, 60), [1, 2], [])],
        "edges": [(2, 0), (2, 1)]},
    # a lid on a jar, written on the lid's side only
    "000004": {"size": (90, 70), "objects": [
        (1, "jar", (10, 30, 60, 85), [], []),
        (2, "lid", (15, 20, 55, 40), [1], [])],
        "edges": [(1, 0)]},
}
VMRD_SPLITS = {"trainval": ["000001", "000002"], "test": ["000003", "000004"]}


def _draw(size, boxes, seed):
    """An image of ``size`` (H, W) with a filled rectangle per continuous box, in distinct colours."""
    rng = np.random.default_rng(seed)
    image = np.full((*size, 3), 40, np.uint8)
    for x1, y1, x2, y2 in boxes:
        image[int(y1):int(y2), int(x1):int(x2)] = rng.integers(60, 255, 3)
    return image


def _nums(tag, values):
    return f"<{tag}>" + "".join(f"<num>{v}</num>" for v in values) + f"</{tag}>"


def write_vmrd(root: Path) -> Path:
    """A VMRD tree under ``root``: ``Annotations/``, ``JPEGImages/``, ``ImageSets/Main/``."""
    for sub in ("Annotations", "JPEGImages", "ImageSets/Main"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    for k, (image_id, scene) in enumerate(VMRD_IMAGES.items()):
        h, w = scene["size"]
        boxes = [(x1 - 1, y1 - 1, x2, y2) for _, _, (x1, y1, x2, y2), _, _ in scene["objects"]]
        cv2.imwrite(str(root / "JPEGImages" / f"{image_id}.jpg"), _draw(scene["size"], boxes, k)[:, :, ::-1])
        objects = "".join(
            f"<object><name>{name}</name><pose>Unspecified</pose><truncated>0</truncated><difficult>0</difficult>"
            f"<bndbox><xmin>{x1}</xmin><ymin>{y1}</ymin><xmax>{x2}</xmax><ymax>{y2}</ymax></bndbox>"
            f"<index>{index}</index>{_nums('father', fathers)}{_nums('children', children)}</object>"
            for index, name, (x1, y1, x2, y2), fathers, children in scene["objects"])
        (root / "Annotations" / f"{image_id}.xml").write_text(
            f"<annotation><folder>VMRD</folder><filename>{image_id}.jpg</filename>"
            f"<size><width>{w}</width><height>{h}</height><depth>3</depth></size>{objects}</annotation>\n")
    for split, ids in VMRD_SPLITS.items():
        (root / "ImageSets" / "Main" / f"{split}.txt").write_text("\n".join(ids) + "\n")
    return root


# COCO-style: per image (H, W), annotations (id, name, [x, y, w, h]) and obstructions by annotation id.
COCO_IMAGES = [
    {"size": (60, 90), "annotations": [(11, "nut", [10.5, 5.0, 20.0, 15.0]), (12, "bolt", [20.0, 10.0, 40.0, 30.0])],
     "obstructions": [(11, 12)], "edges": [(0, 1)]},
    # a 2-cycle, which COCO-style labels can hold (VMRD's cannot)
    {"size": (64, 64), "annotations": [(30, "ring", [0.0, 0.0, 30.0, 30.0]), (31, "chain", [20.0, 20.0, 40.0, 40.0]),
                                       (32, "nut", [50.0, 2.0, 10.0, 10.0])],
     "obstructions": [(30, 31), (31, 30)], "edges": [(0, 1), (1, 0)]},
    {"size": (50, 70), "annotations": [(40, "bolt", [5.0, 5.0, 30.0, 20.0])], "obstructions": [], "edges": []},
]


def write_coco(folder: Path) -> Path:
    """A COCO-style file ``folder/labels.json`` with its PNG images under ``folder/images/``."""
    (folder / "images").mkdir(parents=True, exist_ok=True)
    names = sorted({n for scene in COCO_IMAGES for _, n, _ in scene["annotations"]})
    cats = {n: k + 1 for k, n in enumerate(names)}
    images, annotations, obstructions = [], [], []
    for image_id, scene in enumerate(COCO_IMAGES, start=1):
        h, w = scene["size"]
        boxes = [(x, y, x + bw, y + bh) for _, _, (x, y, bw, bh) in scene["annotations"]]
        cv2.imwrite(str(folder / "images" / f"{image_id}.png"), _draw(scene["size"], boxes, image_id)[:, :, ::-1])
        images.append({"id": image_id, "file_name": f"images/{image_id}.png", "width": w, "height": h})
        annotations += [{"id": a, "image_id": image_id, "category_id": cats[n], "bbox": b, "area": b[2] * b[3],
                         "iscrowd": 0} for a, n, b in scene["annotations"]]
        obstructions += [list(p) for p in scene["obstructions"]]
    data = {"images": images, "annotations": annotations,
            "categories": [{"id": k, "name": n} for n, k in cats.items()], "obstructions": obstructions}
    path = folder / "labels.json"
    path.write_text(json.dumps(data))
    return path
