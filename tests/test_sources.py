"""Real data in: VMRD and COCO-style loaders against hand-made fixtures, the letterbox, and the
simulated source written as COCO and read back."""

import json

import numpy as np
import pytest

from real_data import COCO_IMAGES, VMRD_IMAGES, VMRD_SPLITS, write_coco, write_vmrd
from thesislib.binpicking.sources import (LabelledImage, check_source, letterbox, load_coco, load_simulated,
                                          load_vmrd, parse_vmrd_annotation, real_splits, to_tensors)
from thesislib.binpicking.sources import write_coco as write_coco_style


@pytest.fixture
def vmrd(tmp_path):
    return write_vmrd(tmp_path / "VMRD")


@pytest.fixture
def coco(tmp_path):
    return write_coco(tmp_path / "coco")


# --------------------------------------------------------------------------- VMRD

@pytest.mark.parametrize("split", ["trainval", "test"])
def test_vmrd_edges_boxes_and_splits_by_hand(vmrd, split):
    records = load_vmrd(vmrd, split)
    assert [r.image_id for r in records] == VMRD_SPLITS[split]
    for r in records:
        scene = VMRD_IMAGES[r.image_id]
        assert sorted(map(tuple, r.edges.tolist())) == scene["edges"]
        assert r.names == tuple(o[1] for o in scene["objects"])
        assert r.image.shape == (*scene["size"], 3) and r.image.dtype == np.uint8


def test_vmrd_box_conversion(vmrd):
    chain = load_vmrd(vmrd, "trainval")[0]
    np.testing.assert_array_equal(chain.boxes[0], [10, 10, 40, 30])
    assert chain.boxes[0, 2] - chain.boxes[0, 0] == 30  # pixels 11..40 inclusive: 30 of them
    np.testing.assert_array_equal(chain.boxes[2], [4, 4, 120, 90])


def test_vmrd_reading_is_a_parameter(vmrd):
    records = load_vmrd(vmrd, "trainval", reading="fathers_on_top")
    assert sorted(map(tuple, records[0].edges.tolist())) == [(1, 0), (2, 1)]
    with pytest.raises(ValueError, match="reading must be one of"):
        load_vmrd(vmrd, "trainval", reading="upside_down")


def test_vmrd_has_no_two_cycles_tag_from_edges(vmrd):
    for r in load_vmrd(vmrd, "trainval"):
        assert r.tags["two_cycle_pairs"] == [] and r.tags["edge_in_two_cycle"] == [False] * len(r.edges)


def test_vmrd_bad_input_names_the_file(vmrd, tmp_path):
    with pytest.raises(ValueError, match="split must be one of trainval, test"):
        load_vmrd(vmrd, "train")
    with pytest.raises(ValueError, match="is not a VMRD folder"):
        load_vmrd(tmp_path / "nowhere")
    bad = vmrd / "Annotations" / "000003.xml"
    bad.write_text("<annotation><object><name>x</name>")
    with pytest.raises(ValueError, match="000003.xml is not a readable VOC annotation"):
        load_vmrd(vmrd, "test")
    bad.write_text("<annotation><object><name>x</name><bndbox><xmin>1</xmin><ymin>1</ymin><xmax>5</xmax>"
                   "<ymax>5</ymax></bndbox><index>1</index><father><num>8</num></father></object></annotation>")
    with pytest.raises(ValueError, match="refers to index 8"):
        parse_vmrd_annotation(bad)
    (vmrd / "JPEGImages" / "000001.jpg").unlink()
    with pytest.raises(ValueError, match="000001.jpg is missing"):
        load_vmrd(vmrd, "trainval")


# --------------------------------------------------------------------------- COCO-style

def test_coco_edges_boxes_and_names_by_hand(coco):
    records = load_coco(coco)
    assert len(records) == len(COCO_IMAGES)
    for r, scene in zip(records, COCO_IMAGES):
        assert sorted(map(tuple, r.edges.tolist())) == scene["edges"]
        expected = [[x, y, x + w, y + h] for _, _, (x, y, w, h) in scene["annotations"]]
        np.testing.assert_allclose(r.boxes, expected)
        assert r.names == tuple(n for _, n, _ in scene["annotations"])
        assert r.image.shape == (*scene["size"], 3)
    assert records[1].tags["two_cycle_pairs"] == [[0, 1]]  # COCO-style labels may hold 2-cycles


def test_coco_bad_input_names_the_file(coco):
    data = json.loads(coco.read_text())
    coco.write_text("{not json")
    with pytest.raises(ValueError, match="labels.json is not a readable JSON file"):
        load_coco(coco)
    coco.write_text(json.dumps({**data, "obstructions": [[11, 99]]}))
    with pytest.raises(ValueError, match=r"obstruction \[11, 99\] is not a pair of annotation ids"):
        load_coco(coco)
    coco.write_text(json.dumps({**data, "obstructions": [[11, 30]]}))
    with pytest.raises(ValueError, match="joins annotations of two images"):
        load_coco(coco)
    coco.write_text(json.dumps({"images": []}))
    with pytest.raises(ValueError, match="no annotations, categories"):
        load_coco(coco)


def test_simulated_scenes_round_trip_through_coco(tmp_path):
    scenes = load_simulated(tmp_path / "data", "bin", 3, 64, seed=0, workers=1)
    assert sum(len(s.edges) for s in scenes) > 0
    path = write_coco_style(scenes, tmp_path / "out" / "scenes.json")
    back = load_coco(path)
    assert len(back) == len(scenes)
    for a, b in zip(scenes, back):
        np.testing.assert_array_equal(a.image, b.image)
        np.testing.assert_array_equal(a.boxes, b.boxes)
        assert sorted(map(tuple, a.edges.tolist())) == sorted(map(tuple, b.edges.tolist()))
        assert a.names == b.names


# --------------------------------------------------------------------------- the notebook's view

def test_letterbox_scales_boxes_with_the_image():
    image = np.zeros((50, 100, 3), np.uint8)
    image[10:20, 30:60] = 255  # the box [30, 10, 60, 20]
    out, boxes = letterbox(image, np.array([[30, 10, 60, 20]], np.float32), 64)
    assert out.shape == (64, 64, 3) and out[32:].max() == 0  # the padding is below the image
    np.testing.assert_allclose(boxes, [[19.2, 6.4, 38.4, 12.8]], rtol=1e-6)
    ys, xs = np.nonzero(out[:, :, 0] > 127)
    assert 19 <= xs.min() <= 20 and 37 <= xs.max() <= 38 and 6 <= ys.min() <= 7 and 12 <= ys.max() <= 13
    same, boxes = letterbox(out, boxes, 64)  # a square image of the right size is left as it is
    np.testing.assert_array_equal(same, out)


def test_to_tensors_gives_what_notebook_03_reads(coco):
    images, labels = to_tensors(load_coco(coco), 48)
    assert images.shape == (3, 3, 48, 48) and 0 <= images.min() and images.max() <= 1
    assert set(labels[0]) >= {"boxes", "edges", "tags", "physical_edges"}
    assert labels[0]["boxes"].max() <= 48


def test_check_source_refuses_bad_roots_before_any_work(vmrd, coco, tmp_path):
    assert check_source("simulated", None) is None
    assert check_source("vmrd", str(vmrd)) == vmrd and check_source("coco", str(coco)) == coco
    with pytest.raises(ValueError, match="data_source must be one of simulated, vmrd, coco"):
        check_source("kitti", None)
    with pytest.raises(ValueError, match="data_root must be a VMRD folder"):
        check_source("vmrd", None)
    with pytest.raises(ValueError, match="lacks ImageSets/Main/test.txt"):
        (vmrd / "ImageSets" / "Main" / "test.txt").unlink()
        check_source("vmrd", str(vmrd))
    with pytest.raises(ValueError, match="data_root must be a COCO-style JSON file"):
        check_source("coco", str(tmp_path))


def test_real_splits(vmrd, coco):
    train, val = real_splits("vmrd", vmrd, 10, 10)
    assert [r.image_id for r in train] == VMRD_SPLITS["trainval"] and [r.image_id for r in val] == VMRD_SPLITS["test"]
    train, val = real_splits("coco", coco, 10, 1)
    assert [r.image_id for r in train] == ["1", "2"] and [r.image_id for r in val] == ["3"]
    train, val = real_splits("coco", coco, 1, 5)  # at least one image trains
    assert len(train) == 1 and len(val) == 2


def test_labelled_image_validates_edges():
    with pytest.raises(ValueError, match="out of range"):
        LabelledImage(np.zeros((4, 4, 3), np.uint8), [[0, 0, 1, 1]], [[0, 1]], ["a"], "x")
    with pytest.raises(ValueError, match="listed twice"):
        LabelledImage(np.zeros((4, 4, 3), np.uint8), [[0, 0, 1, 1]] * 2, [[0, 1], [0, 1]], ["a", "b"], "x")
