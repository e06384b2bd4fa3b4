"""The spherical-cap data and the planar / spherical circle RPNs of Section 4.4."""

import numpy as np
import pytest
import torch

from thesislib.spherical.chapters import parse_channels
from thesislib.spherical import quadrature_weights, s2_grid
from thesislib.spherical.caps import random_caps
from thesislib.spherical.rpn import (CircleRPN, absolute_percentage_error, count_parameters, errors_at,
                                     interleaved_jobs, p20_at, p20_curve, predict_diameters, targets, train_for)


def area_fraction(images, b=16):
    """Fraction of the sphere covered, with the grid's quadrature (weights sum to 2 over beta)."""
    w = quadrature_weights(b) / 2
    return (images * w[None, :, None]).sum(axis=(1, 2)) / (2 * b)


def test_caps_cover_their_area_and_stay_in_the_band():
    caps = random_caps(300, np.random.default_rng(0))
    exact = (1 - np.cos(caps.diameters / 2)) / 2  # a cap of angular radius r covers (1 - cos r) / 2 of the sphere
    assert np.abs(area_fraction(caps.images) - exact).mean() < 0.005
    lat = 90 - np.degrees(caps.centres[:, 0])
    lon = np.degrees(caps.centres[:, 1]) - 180
    assert np.all(np.abs(lat) <= 45) and np.all(np.abs(lon) <= 72)
    assert np.all((caps.diameters >= np.pi / 8) & (caps.diameters < np.pi / 2))
    assert set(np.unique(caps.images)) <= {0.0, 1.0}


def test_antialiased_caps_are_closer_to_the_exact_area():
    binary = random_caps(200, np.random.default_rng(1))
    smooth = random_caps(200, np.random.default_rng(1), antialias=True)
    assert np.allclose(binary.diameters, smooth.diameters)
    exact = (1 - np.cos(binary.diameters / 2)) / 2
    assert np.abs(area_fraction(smooth.images) - exact).mean() < 0.5 * np.abs(area_fraction(binary.images) - exact).mean()
    assert smooth.images.min() >= 0 and smooth.images.max() <= 1 and 0 < np.mean((smooth.images > 0) & (smooth.images < 1))


def test_caps_anywhere_and_the_radius_reading():
    caps = random_caps(2000, np.random.default_rng(2), anywhere=True)
    lat = 90 - np.degrees(caps.centres[:, 0])
    assert np.abs(lat).max() > 60  # near the poles too
    assert np.mean(np.abs(lat) > 45) == pytest.approx(1 - np.sin(np.radians(45)), abs=0.05)  # uniform in area
    as_radius = random_caps(50, np.random.default_rng(3), reading="radius")
    exact = (1 - np.cos(as_radius.diameters)) / 2
    assert np.abs(area_fraction(as_radius.images) - exact).mean() < 0.01


@pytest.mark.parametrize("kwargs, match", [(dict(n=-1), "n must"), (dict(diameter_range=(1.0, 0.5)), "diameter_range"),
                                           (dict(reading="width"), "reading"), (dict(b=0), "b must")])
def test_caps_reject_bad_parameters(kwargs, match):
    args = dict(n=2, rng=np.random.default_rng(0))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        random_caps(**args)


@pytest.mark.parametrize("kind", ["planar", "spherical"])
def test_rpn_shapes_and_parameters(kind):
    model = CircleRPN(kind, 2)
    obj, reg = model(torch.zeros(3, 32, 32))
    assert obj.shape == (3, 3, 8, 8) and reg.shape == (3, 3, 3, 8, 8)
    counts = [count_parameters(CircleRPN(kind, c)) for c in (1, 3, 13)]
    assert counts == sorted(counts) and counts[0] < counts[-1]
    with pytest.raises(ValueError, match="kind"):
        CircleRPN("hyperbolic", 1)
    with pytest.raises(ValueError, match="c must"):
        CircleRPN(kind, 0)


def test_positive_anchor_is_nearest_position_and_size():
    caps = random_caps(50, np.random.default_rng(4))
    t = targets(caps)
    beta, alpha = s2_grid(4)
    # the regression target undoes the anchor: the anchor's diameter times exp(target) is the cap's
    anchors = np.array([0.5, 0.85, 1.3])
    assert np.allclose(anchors[t["a"].numpy()] * np.exp(t["reg"][:, 0].numpy()), caps.diameters, rtol=1e-5)
    assert np.all(np.abs(t["reg"][:, 1].numpy()) <= 0.5 + 1e-6)  # within half a position spacing in beta
    assert np.all(np.abs(beta[t["j"].numpy()] - caps.centres[:, 0]) <= np.pi / 16 + 1e-9)


@pytest.mark.parametrize("kind, epochs", [("spherical", 10), ("planar", 30)])
def test_rpns_learn_better_than_any_constant(kind, epochs):
    """After a few seconds of training on 1 024 caps, the held-out error is below that of the best
    constant prediction of the diameter (about 36 %)."""
    train, val = random_caps(1024, np.random.default_rng(5)), random_caps(128, np.random.default_rng(6))
    constant = 100 * min(np.mean(np.abs(c - val.diameters) / val.diameters) for c in np.linspace(0.4, 1.6, 121))
    torch.manual_seed(0)
    model = CircleRPN(kind, 3)
    history = train_for(model, train, val, budget_s=1e9, seed=0, max_epochs=epochs)
    assert history["epochs"] == epochs and history["time_s"] == sorted(history["time_s"])
    assert history["epoch"] == list(range(epochs + 1)) and history["time_s"][0] == 0.0  # evaluated before training too
    assert history["val_ape"][-1] < constant < history["val_ape"][0]
    assert predict_diameters(model, torch.as_tensor(val.images)).shape == (128,)
    assert absolute_percentage_error(model, val) == pytest.approx(history["val_ape"][-1])
    with pytest.raises(ValueError, match="budget_s"):
        train_for(model, train, val, budget_s=0)


def test_training_stops_past_the_budget_and_after_min_epochs():
    train, val, test = (random_caps(64, np.random.default_rng(k)) for k in (1, 2, 3))
    history = train_for(CircleRPN("planar", 1), train, val, budget_s=1e-6, seed=0, min_epochs=3, test=test)
    # evaluated before training, after the first batch (the budget, mid-epoch), then after each epoch
    assert history["epochs"] == 3 and history["epoch"] == [0, 0.5, 1, 2, 3] and history["test_errors"][0].shape == (64,)
    assert history["time_s"][1] >= 1e-6 and history["time_s"] == sorted(history["time_s"])
    assert errors_at(history, seconds=1e-6) is not None and errors_at(history, epoch=3) is not None
    # without min_epochs it stops at the budget's evaluation, mid-epoch
    short = train_for(CircleRPN("planar", 1), train, val, budget_s=1e-6, seed=0)
    assert short["epoch"] == [0, 0.5] and short["epochs"] == 0
    with pytest.raises(ValueError, match="min_epochs"):
        train_for(CircleRPN("planar", 1), train, val, budget_s=1.0, min_epochs=-1)


def _history(times, errors):
    """A made-up run: evaluations at ``times`` with per-cap errors ``errors`` (one row each)."""
    errors = [np.asarray(e, np.float32) for e in errors]
    return {"time_s": list(times), "epoch": list(range(len(times))), "val_errors": errors, "test_errors": errors,
            "val_ape": [float(e.mean()) for e in errors], "epochs": len(times) - 1}


def test_errors_are_read_at_exactly_the_budget():
    """At the budget the errors are interpolated between the evaluations around it: a run whose
    last epoch ends well past the budget gets no credit for the extra time (it did before)."""
    h = _history([0.0, 4.0, 12.0], [[50, 70], [30, 40], [10, 20]])
    assert errors_at(h, seconds=10.0) == pytest.approx([15, 25])  # 3/4 of the way from 4 s to 12 s
    assert errors_at(h, seconds=4.0) == pytest.approx([30, 40]) and errors_at(h, seconds=0.0) == pytest.approx([50, 70])
    assert errors_at(h, seconds=12.5) is None
    assert errors_at(h, epoch=1) == pytest.approx([30, 40]) and errors_at(h, epoch=3) is None
    with pytest.raises(ValueError, match="exactly one"):
        errors_at(h, seconds=1.0, epoch=1)


def test_percentile_summaries():
    runs = [_history([0.0, 1.0, 2.0, 3.0], [[60.0], [30.0], [20.0], [10.0]]),
            _history([0.0, 1.5, 3.5], [[60.0], [40.0], [25.0]])]
    curve = p20_curve(runs)
    assert curve["time_s"] == [0.0, 1.25, 2.75]  # evaluations reached by every run
    assert curve["p20_ape"] == pytest.approx([60.0, 32.0, 21.0])
    # at 3 s: 10 (run 1) and 40 + (25 - 40) * 1.5 / 2 = 28.75 (run 2, interpolated)
    assert p20_at(runs, 3.0) == pytest.approx(10.0 + 0.2 * (28.75 - 10.0))
    assert p20_at(runs, 3.2) is None


def test_jobs_interleave_the_kinds():
    for channels in ([1, 3], [1, 3, 13], [1, 2, 3, 5, 7, 9, 11, 13]):  # even and odd counts of c
        jobs = interleaved_jobs(("planar", "spherical"), channels, runs=4)
        assert sorted(jobs) == sorted((k, c, r) for k in ("planar", "spherical") for c in channels for r in range(4))
        pairs = [jobs[i:i + 2] for i in range(0, len(jobs), 2)]
        assert all({a[0], b[0]} == {"planar", "spherical"} and a[1:] == b[1:] for a, b in pairs)  # back to back
        for c in channels:  # for each c, each kind goes first in half the runs
            firsts = [a[0] for a, _ in pairs if a[1] == c]
            assert firsts.count("planar") == firsts.count("spherical") == 2


@pytest.mark.parametrize("device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(
    not torch.cuda.is_available(), reason="no CUDA device"))])
def test_the_rpn_trains_and_predicts_on_the_given_device(device):
    train, val = random_caps(64, np.random.default_rng(1)), random_caps(32, np.random.default_rng(2))
    model = CircleRPN("planar", 1).to(device)
    history = train_for(model, train, val, budget_s=1e9, seed=0, max_epochs=1)
    assert next(model.parameters()).device.type == device and history["epochs"] == 1
    diameters = predict_diameters(model, torch.as_tensor(val.images))  # images on the CPU, moved batch by batch
    assert isinstance(diameters, np.ndarray) and diameters.shape == (32,)


def test_a_run_killed_inside_a_job_continues_with_the_same_numbers(tmp_path, monkeypatch):
    """The job's state is kept after every epoch (here: at once); a run killed during an epoch's
    evaluation, started again in the same job, ends with the weights and errors of a run never
    stopped (epochs are counted, not seconds, so that the machine's speed does not enter)."""
    from thesislib import jobs
    from thesislib.spherical import rpn

    train, val = random_caps(64, np.random.default_rng(5)), random_caps(16, np.random.default_rng(6))

    def fresh():
        torch.manual_seed(0)
        return CircleRPN("planar", 1)

    whole = fresh()
    reference = train_for(whole, train, val, budget_s=1e9, seed=0, max_epochs=4)
    monkeypatch.setattr(rpn, "RESUME_EVERY_S", 0.0)
    monkeypatch.setattr(jobs, "_CURRENT", tmp_path / "rpn_run-x")
    errors, calls = rpn.percentage_errors, []

    def dies(*args, **kwargs):
        calls.append(1)
        if len(calls) == 4:  # the evaluation after epoch 3
            raise KeyboardInterrupt
        return errors(*args, **kwargs)

    monkeypatch.setattr(rpn, "percentage_errors", dies)
    with pytest.raises(KeyboardInterrupt):
        train_for(fresh(), train, val, budget_s=1e9, seed=0, max_epochs=4)
    assert list(tmp_path.glob(".rpn_run-x.rpn.resume.pt"))
    again = fresh()
    history = train_for(again, train, val, budget_s=1e9, seed=0, max_epochs=4)
    assert len(calls) == 4 + 2  # resumed after epoch 2: the evaluations after epochs 3 and 4 only
    assert history["epoch"] == reference["epoch"] == [0, 1, 2, 3, 4]
    assert history["val_ape"] == reference["val_ape"]
    for name, value in whole.state_dict().items():
        assert torch.equal(value, again.state_dict()[name]), name
