"""What the training loops share (``thesislib.training``): the schedule against its formula, and a
loop killed midway that continues from its saved state with the numbers of a loop never stopped."""

import json
import math

import numpy as np
import pytest
import torch

from thesislib import jobs
from thesislib.training import Resume, device_of, parameter_count, resume_for, warm_up_cosine


class Killed(Exception):
    pass


def test_the_schedule_warms_up_linearly_then_follows_a_cosine():
    optimiser = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=1.0)
    schedule = warm_up_cosine(optimiser, 20, 0.1)  # two warm-up iterations
    rates = []
    for _ in range(20):
        rates.append(optimiser.param_groups[0]["lr"])
        optimiser.step()
        schedule.step()
    assert rates[:3] == pytest.approx([0.5, 1.0, 1.0])
    assert rates[11] == pytest.approx(0.5 * (1 + math.cos(math.pi * 9 / 18)))
    assert rates[-1] < 0.01


def test_the_device_and_the_trainable_parameters_of_a_model():
    model = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.Linear(2, 1))
    model[1].weight.requires_grad_(False)
    assert device_of(model) == torch.device("cpu") and parameter_count(model) == 3 * 2 + 2 + 1


def test_resume_keeps_the_lists_it_is_given_and_leaves_nothing_when_cleared(tmp_path):
    curve = [1, 2]
    resume = Resume(tmp_path / "state.pt", every_s=0).keep(curve=curve)
    resume.save({"t": 3, "weights": torch.arange(3.0)})
    curve.append(99)
    again = [0]
    state = Resume(tmp_path / "state.pt").keep(curve=again).load()
    assert state["t"] == 3 and torch.equal(state["weights"], torch.arange(3.0)) and again == [1, 2]
    resume.clear()
    assert Resume(tmp_path / "state.pt").load() is None and not list(tmp_path.iterdir())
    (tmp_path / "state.pt").write_bytes(b"not a checkpoint")
    assert Resume(tmp_path / "state.pt").load() is None  # damaged: training starts again
    Resume(tmp_path / "state.pt").save({"t": 1})
    assert Resume(tmp_path / "state.pt").load("meta") is None  # saved for another kind of device


def test_a_job_names_its_resume_file_beside_its_folder_and_deletes_it_once_written(tmp_path, monkeypatch):
    assert resume_for("x") is None  # outside a job
    stale = tmp_path / ".probe-1.detector.resume.pt"
    stale.write_bytes(b"state")
    jobs.execute(jobs.Job(jobs.probe, {"x": 1}), str(tmp_path / "probe-1"))
    assert jobs.current_folder() is None and not stale.exists()  # reset, and the state deleted
    assert json.loads((tmp_path / "probe-1" / "done.json").read_text())["threads"] == 1  # off a SLURM job
    monkeypatch.setattr(jobs, "_CURRENT", tmp_path / "relation_job-abc")
    assert resume_for("relations").path == tmp_path / ".relation_job-abc.relations.resume.pt"


def _relation_records():
    from thesislib.binpicking.relations.training import SceneRecord

    gen = torch.Generator().manual_seed(0)
    boxes = torch.tensor([[4, 4, 30, 30], [20, 20, 50, 50], [40, 8, 60, 28]], dtype=torch.float32)
    return [SceneRecord(torch.randn(8, 8, 8, generator=gen), boxes, np.array([[0, 1], [1, 0], [2, 1]])) for _ in range(6)]


def _gn():
    from thesislib.binpicking.relations.arms import make_model

    torch.manual_seed(0)
    return make_model("gn", 4, 2.0, in_channels=8)


def test_relationship_training_killed_midway_continues_to_the_same_weights(tmp_path):
    from thesislib.binpicking.relations.training import train_relations

    records = _relation_records()
    whole = _gn()
    reference = train_relations(whole, records, 64, 8, seed=3, progress=False, checkpoints=[0, 4, 8],
                                on_checkpoint=lambda m: {"n": len(records)})

    def die_at(t):
        def check(model):
            calls.append(1)
            if len(calls) == t:
                raise Killed
            return {"n": len(records)}
        return check

    calls, resume = [], Resume(tmp_path / "relations.pt", every_s=0)
    with pytest.raises(Killed):  # killed at its checkpoint of iteration 4, after the state of iteration 3
        train_relations(_gn(), records, 64, 8, seed=3, progress=False, checkpoints=[0, 4, 8], on_checkpoint=die_at(2),
                        resume=resume)
    assert resume.path.is_file()
    again = _gn()
    history = train_relations(again, records, 64, 8, seed=3, progress=False, checkpoints=[0, 4, 8],
                              on_checkpoint=lambda m: {"n": len(records)}, resume=resume)
    assert resume.path.exists()  # kept until the job's folder is written (thesislib.jobs.execute deletes it)
    assert history["loss"] == reference["loss"] and history["checkpoints"] == [0, 4, 8]
    for name, value in whole.state_dict().items():
        assert torch.equal(value, again.state_dict()[name]), name


def test_detector_training_killed_midway_continues_to_the_same_weights(tmp_path):
    from thesislib.binpicking.detection.detector import make_detector, train_detector

    gen = torch.Generator().manual_seed(1)
    images = (torch.rand(4, 3, 64, 64, generator=gen) * 255).to(torch.uint8)
    boxes = [np.array([[8, 8, 30, 30], [34, 30, 60, 58]], np.float32)] * 4

    def fresh():
        torch.manual_seed(0)
        return make_detector(64, width=4, anchor_sizes=(16, 32))

    whole = fresh()
    reference = train_detector(whole, images, boxes, 4, batch=2, progress=False)
    curve = []

    def die(t, seconds):
        curve.append(t)
        if t == 2:
            raise Killed

    resume = Resume(tmp_path / "detector.pt", every_s=0).keep(curve=curve)
    with pytest.raises(Killed):
        train_detector(fresh(), images, boxes, 4, batch=2, progress=False, checkpoints=[1, 2, 3, 4],
                       on_checkpoint=die, resume=resume)
    curve.clear()
    again = fresh()
    losses = train_detector(again, images, boxes, 4, batch=2, progress=False, checkpoints=[1, 2, 3, 4],
                            on_checkpoint=lambda t, s: curve.append(t), resume=resume)
    assert losses == reference and curve == [1, 2, 3, 4]  # the curve up to the saved state, then the rest
    for name, value in whole.state_dict().items():
        assert torch.equal(value, again.state_dict()[name]), name
