"""Real data in: VMRD and COCO-style loaders against hand-made fixtures, the letterbox, and the
simulated source written as COCO and read back."""

import json

import numpy as np
import torch
import pytest

from real_data import COCO_IMAGES, VMRD_IMAGES, VMRD_SPLITS, write_coco, write_vmrd
from thesislib.binpicking.sources import (LabelledImage, check_source, cycle_tags, letterbox, load_coco,
                                          load_simulated, load_vmrd, parse_vmrd_annotation, real_splits, to_tensors)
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
    template = ("<annotation>{}</annotation>", "<object><name>x</name><bndbox><xmin>1</xmin><ymin>1</ymin><xmax>5</xmax>"
                "<ymax>5</ymax></bndbox><index>{}</index><father>{}</father><children>{}</children></object>")
    obj = lambda index, fathers="", children="": template[1].format(index, fathers, children)
    for message, body in {"both father and child": obj(1, "<num>2</num>", "<num>2</num>") + obj(2),
                          "each other's father": obj(1, "<num>2</num>") + obj(2, "<num>1</num>"),
                          "is not an integer": obj("1.7") + obj(2)}.items():
        bad.write_text(template[0].format(body))
        with pytest.raises(ValueError, match=message):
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
    with pytest.raises(ValueError, match="no annotations, categories, obstructions"):
        load_coco(coco)
    without = {k: v for k, v in data.items() if k != "obstructions"}
    coco.write_text(json.dumps(without))  # a plain COCO file: refused, not read as "no edges"
    with pytest.raises(ValueError, match="a plain COCO file has no obstruction labels"):
        load_coco(coco)
    anns = data["annotations"]
    cases = {
        "two entries of annotations share an id": {"annotations": anns + [{**anns[0]}]},
        "which categories does not list": {"annotations": [{**anns[0], "category_id": 99}] + anns[1:]},
        "which images does not list": {"annotations": [{**anns[0], "image_id": 99}] + anns[1:]},
        "needs an integer id": {"annotations": [{k: v for k, v in anns[0].items() if k != "id"}] + anns[1:]},
        "no bbox": {"annotations": [{**anns[0], "bbox": [1, 2, "3", 4]}] + anns[1:]},
        "self-loop": {"obstructions": [[11, 11]]},
        "listed twice": {"obstructions": [[11, 12], [11, 12]]},
    }
    for message, change in cases.items():
        coco.write_text(json.dumps({**data, **change}))
        with pytest.raises(ValueError, match=message):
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
    assert images.shape == (3, 3, 48, 48) and images.dtype == torch.uint8  # a quarter of float32's memory
    assert set(labels[0]) >= {"boxes", "edges", "tags", "physical_edges", "visible_pixels"}
    assert labels[0]["visible_pixels"] is None  # a COCO file does not say how much of an object is visible
    # image 1 is 90 wide, 60 high: scaled by 48 / 90 on both axes; its first box is [10.5, 5, 30.5, 20]
    np.testing.assert_allclose(labels[0]["boxes"][0], np.array([10.5, 5.0, 30.5, 20.0]) * 48 / 90, rtol=1e-6)
    assert images[0, :, 32:].max() == 0  # 60 * 48 / 90 = 32 rows of image, then padding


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
    coco.write_text("{broken")  # a malformed file is refused here, before any work, naming data_root
    with pytest.raises(ValueError, match="data_root must be a COCO-style JSON file.*not a readable JSON file"):
        check_source("coco", str(coco))


def test_real_splits(vmrd, coco):
    train, val, test, skipped = real_splits("vmrd", vmrd, 10, 1, 10)
    assert [r.image_id for r in train] == VMRD_SPLITS["trainval"] and skipped == []
    assert [r.image_id for r in val + test] == VMRD_SPLITS["test"] and len(val) == len(test) == 1
    assert [r.image_id for r in real_splits("vmrd", vmrd, 1, 10, 10)[0]] == ["000001"]
    train, val, test, _ = real_splits("coco", coco, 10, 1, 1)
    assert [r.image_id for r in train] == ["1"] and [r.image_id for r in val] == ["2"] and [r.image_id for r in test] == ["3"]
    train, val, test, _ = real_splits("coco", coco, 1, 5, 5)  # at least one image trains and one tests
    assert len(train) == 1 and len(val) == 1 and len(test) == 1
    (vmrd / "ImageSets" / "Main" / "test.txt").write_text("000003\n")
    with pytest.raises(ValueError, match="training, validation and test need at least one image each"):
        real_splits("vmrd", vmrd, 10, 1, 1)


def test_real_splits_leave_out_contradictory_vmrd_files_and_say_why(vmrd):
    xml = vmrd / "Annotations" / "000002.xml"
    xml.write_text(xml.read_text().replace("<index>7</index><father></father>", "<index>7</index><father><num>9</num></father>")
                   .replace("<index>9</index><father></father>", "<index>9</index><father><num>7</num></father>"))
    with pytest.raises(ValueError, match="000002.xml: objects (7 and 9|9 and 7) are each other's father"):
        load_vmrd(vmrd, "trainval")
    train, val, test, skipped = real_splits("vmrd", vmrd, 10, 1, 10)
    assert [r.image_id for r in train] == ["000001"] and len(val) == len(test) == 1
    assert len(skipped) == 1 and skipped[0][0] == "000002" and "each other's father" in skipped[0][1]
    # an image in both splits is refused
    (vmrd / "ImageSets" / "Main" / "test.txt").write_text("000003\n000001\n")
    with pytest.raises(ValueError, match="000001 is in both trainval and test"):
        real_splits("vmrd", vmrd, 10, 1, 10)


def test_cycle_tags_follow_the_given_edge_order():
    tags = cycle_tags(np.array([[2, 0], [0, 1], [1, 0]]), 3)
    assert tags["edge_in_two_cycle"] == [False, True, True] and tags["two_cycle_pairs"] == [[0, 1]]


def test_labelled_image_validates_edges():
    with pytest.raises(ValueError, match="out of range"):
        LabelledImage(np.zeros((4, 4, 3), np.uint8), [[0, 0, 1, 1]], [[0, 1]], ["a"], "x")
    with pytest.raises(ValueError, match="listed twice"):
        LabelledImage(np.zeros((4, 4, 3), np.uint8), [[0, 0, 1, 1]] * 2, [[0, 1], [0, 1]], ["a", "b"], "x")
