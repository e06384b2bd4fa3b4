"""Notebook 03's relationship runs kept on disk (``thesislib.binpicking.pipeline``), which
notebook 09 reads: one training, the same numbers read back, a key that follows what the run
depends on, and a corrupt checkpoint trained again."""

import numpy as np
import pytest
import torch

from thesislib.binpicking.pipeline import (RelationSettings, detector_slices, fragment_masks, relation_key, relation_run,
                                           split_family)
from thesislib.binpicking.relation_training import SceneRecord

S = 64


def _records(n, seed):
    gen = torch.Generator().manual_seed(seed)
    out = []
    for _ in range(n):
        boxes = torch.tensor([[4, 4, 30, 30], [20, 20, 50, 50], [40, 8, 60, 28]], dtype=torch.float32)
        out.append(SceneRecord(torch.randn(8, S // 8, S // 8, generator=gen), boxes, np.array([[0, 1], [1, 0]]),
                               boxes.numpy() + 1.0))
    return {"train": out[: n - 4], "val": out[n - 4: n - 2], "test": out[n - 2:]}


def _family(n=10):
    images = torch.zeros(n, 3, S, S, dtype=torch.uint8)
    labels = [{"boxes": np.array([[4, 4, 30, 30]], np.float32), "edges": np.zeros((0, 2), np.int64),
               "visible_pixels": np.array([50 + k])} for k in range(n)]
    return split_family(images, labels, n - 4, 2)


SETTINGS = RelationSettings("gn", width=4, margin=2.0, iterations=3, checkpoints=1, imbalance="ratio", seed=0)


def test_a_relationship_run_trains_once_and_reads_the_same_numbers(tmp_path):
    records, calls = _records(10, 0), []
    lazy = lambda: calls.append(1) or records
    key = relation_key("detector", _family(), 0.5, SETTINGS, None, "cpu")
    model, first = relation_run(tmp_path, key, SETTINGS, lazy, S, None, "cpu", in_channels=8)
    again, second = relation_run(tmp_path, key, SETTINGS, lazy, S, None, "cpu", in_channels=8)
    assert calls == [1] and not first["cached"] and second["cached"]  # the records are not even made the second time
    for boxes in ("pred", "gt"):
        assert second["held_out"][boxes]["threshold"] == first["held_out"][boxes]["threshold"]
        assert second["held_out"][boxes]["test_f1"] == first["held_out"][boxes]["test_f1"]
        assert np.array_equal(second["held_out"][boxes]["counts"], first["held_out"][boxes]["counts"])
    assert second["curves"] == first["curves"] and second["seconds"] == first["seconds"]
    for a, b in zip(model.state_dict().values(), again.state_dict().values()):
        assert torch.equal(a, b)
    # a truncated checkpoint fails its checksum: trained again, not served
    weights = tmp_path / "relations" / key / "model.pt"
    weights.write_bytes(weights.read_bytes()[:64])
    _, third = relation_run(tmp_path, key, SETTINGS, lazy, S, None, "cpu", in_channels=8)
    assert not third["cached"] and calls == [1, 1]


def test_two_processes_asking_for_one_run_train_it_once(tmp_path):
    """The folder's lock: the second caller waits for the first to train, then reads its run."""
    import threading

    records, calls, outs = _records(10, 0), [], []
    lazy = lambda: calls.append(1) or records
    key = relation_key("detector", _family(), 0.5, SETTINGS, None, "cpu")
    work = lambda: outs.append(relation_run(tmp_path, key, SETTINGS, lazy, S, None, "cpu", in_channels=8)[1])
    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert calls == [1] and sorted(o["cached"] for o in outs) == [False, True]


def test_the_key_follows_data_settings_detector_and_device():
    family = _family()
    key = relation_key("detector", family, 0.5, SETTINGS, None, "cpu")
    assert key == relation_key("detector", _family(), 0.5, SETTINGS, None, "cpu")
    changed = _family()
    changed["labels"][3]["edges"] = np.array([[0, 0]])
    other_images = _family()
    other_images["images"][0, 0, 0, 0] = 1
    assert len({key, relation_key("other", family, 0.5, SETTINGS, None, "cpu"),
                relation_key("detector", family, 0.4, SETTINGS, None, "cpu"),
                relation_key("detector", family, 0.5, RelationSettings(**{**SETTINGS.__dict__, "seed": 1}), None, "cpu"),
                relation_key("detector", changed, 0.5, SETTINGS, None, "cpu"),
                relation_key("detector", other_images, 0.5, SETTINGS, None, "cpu"),
                relation_key("detector", split_family(family["images"], family["labels"], 5, 3), 0.5, SETTINGS, None, "cpu"),
                relation_key("detector", family, 0.5, SETTINGS, None, "cuda")}) == 8


def test_splits_and_fragments():
    family = _family()
    assert (family["train"], family["val"], family["test"]) == (slice(0, 6), slice(6, 8), slice(8, None))
    fit, held = detector_slices({"bin": family}, 2)
    assert fit["bin"] == range(0, 4) and held["bin"] == slice(4, 6)
    fit, held = detector_slices({"bin": family}, 100)  # the detector keeps at least one training scene
    assert fit["bin"] == range(0, 1)
    masks = fragment_masks({"bin": family}, 55, 256)
    assert [m.tolist() for m in masks["bin"][:7]] == [[True]] * 5 + [[False]] * 2
    family["labels"][0]["visible_pixels"] = None
    assert fragment_masks({"bin": family}, 55, 256) is None
