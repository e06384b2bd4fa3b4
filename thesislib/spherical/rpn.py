"""The region-proposal network with bounding circles of the thesis's Figure 4.7, in a planar and a
spherical version that differ only in their two convolutions.

- Backbone: planar ``Conv2d(1, c, 5, stride 2)`` and ``Conv2d(c, 2c, 3, stride 2)`` on the 32 × 32
  equirectangular image; spherical ``S2Conv(1, c, 16, 8)`` and ``SO3Conv(c, 2c, 8, 4)`` followed by
  a maximum over the third Euler angle. Both give a ``(2c, 8, 8)`` map on the positions
  ``(beta_j, alpha_k)`` of the bandwidth-4 grid.
- Head (identical): a 1 × 1 convolution with ReLU, then per position and anchor (1 × 1
  convolutions) an objectness logit and a circle regression ``(log(d / D_a), d_beta, d_alpha)``.

Each image has one cap; its positive anchor is the one at the grid position nearest to the cap's
centre whose diameter ``D_a`` is nearest to the cap's in log scale. The prediction is the circle of
the anchor with the highest objectness.
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ..arguments import integer
from ..training import random_state, resume_for, set_random_state
from .caps import Caps
from .grid import s2_grid, s2_points
from .layers import S2Conv, SO3Conv

KINDS = ("planar", "spherical")
ANCHOR_DIAMETERS = (0.5, 0.85, 1.3)  # radians: the caps' diameters lie in [pi/8, pi/2[
FEATURE_BANDWIDTH = 4  # the 8 x 8 grid of anchor positions

RESUME_EVERY_S = 300.0  # how often a job's training state is kept (thesislib.training.Resume)


class CircleRPN(nn.Module):
    """``forward(images (B, 2b, 2b))`` → ``(objectness (B, A, 8, 8), regression (B, A, 3, 8, 8))``."""

    def __init__(self, kind: str, c: int, b: int = 16, anchors=ANCHOR_DIAMETERS):
        super().__init__()
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
        integer("c", c, low=1)
        if b != 4 * FEATURE_BANDWIDTH:
            raise ValueError(f"b must be {4 * FEATURE_BANDWIDTH} (32 x 32 images, as in the thesis); got {b!r}")
        self.kind, self.c, self.b = kind, c, b
        self.register_buffer("anchors", torch.tensor(anchors, dtype=torch.float32))
        if kind == "planar":
            self.conv1 = nn.Conv2d(1, c, 5, stride=2, padding=2)
            self.conv2 = nn.Conv2d(c, 2 * c, 3, stride=2, padding=1)
        else:
            self.conv1 = S2Conv(1, c, b, b // 2)
            self.conv2 = SO3Conv(c, 2 * c, b // 2, FEATURE_BANDWIDTH)
        a = len(anchors)
        self.head = nn.Conv2d(2 * c, 2 * c, 1)
        self.objectness = nn.Conv2d(2 * c, a, 1)
        self.regression = nn.Conv2d(2 * c, 3 * a, 1)

    def features(self, images: torch.Tensor) -> torch.Tensor:
        x = images.unsqueeze(1)
        x = F.relu(self.conv2(F.relu(self.conv1(x))))
        if self.kind == "spherical":
            x = x.amax(dim=-1)  # (B, 2c, beta, alpha, gamma) -> positions (beta, alpha)
        return x

    def forward(self, images: torch.Tensor):
        h = F.relu(self.head(self.features(images)))
        B, _, J, K = h.shape
        return self.objectness(h), self.regression(h).view(B, -1, 3, J, K)


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def _positions() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    beta, alpha = s2_grid(FEATURE_BANDWIDTH)
    return beta, alpha, s2_points(beta[:, None], alpha[None, :])  # (8, 8, 3)


def targets(caps: Caps, anchors=ANCHOR_DIAMETERS) -> dict[str, torch.Tensor]:
    """The positive anchor ``(a, j, k)`` of every image and its regression target."""
    beta, alpha, points = _positions()
    centres = s2_points(caps.centres[:, 0], caps.centres[:, 1])
    angle = np.arccos(np.clip(np.einsum("jkd,nd->njk", points, centres), -1, 1))
    flat = angle.reshape(len(caps.diameters), -1).argmin(axis=1)
    j, k = np.unravel_index(flat, angle.shape[1:])
    log_d = np.log(caps.diameters)
    a = np.abs(log_d[:, None] - np.log(np.asarray(anchors))[None, :]).argmin(axis=1)
    spacing = np.pi / (2 * FEATURE_BANDWIDTH)
    d_alpha = (caps.centres[:, 1] - alpha[k] + np.pi) % (2 * np.pi) - np.pi
    reg = np.stack([log_d - np.log(np.asarray(anchors)[a]), (caps.centres[:, 0] - beta[j]) / spacing,
                    d_alpha * np.sin(caps.centres[:, 0]) / spacing], axis=1)
    return {"a": torch.as_tensor(a), "j": torch.as_tensor(j), "k": torch.as_tensor(k),
            "reg": torch.as_tensor(reg, dtype=torch.float32)}


def loss_fn(model: CircleRPN, images: torch.Tensor, t: dict) -> torch.Tensor:
    obj, reg = model(images)
    B = len(images)
    target = torch.zeros_like(obj)
    idx = torch.arange(B, device=obj.device)
    target[idx, t["a"], t["j"], t["k"]] = 1.0
    n_anchors = obj[0].numel()
    objectness = F.binary_cross_entropy_with_logits(obj, target,
                                                    pos_weight=torch.tensor(float(n_anchors - 1), device=obj.device))
    regression = F.smooth_l1_loss(reg[idx, t["a"], :, t["j"], t["k"]], t["reg"], beta=0.1)
    return objectness + regression


@torch.no_grad()
def predict_diameters(model: CircleRPN, images: torch.Tensor, batch: int = 256) -> np.ndarray:
    """Curved diameter of the highest-objectness anchor of each image (on the model's device)."""
    was = model.training
    model.eval()
    out = []
    device = model.anchors.device
    for s in range(0, len(images), batch):
        obj, reg = model(images[s:s + batch].to(device))
        B, A, J, K = obj.shape
        best = obj.reshape(B, -1).argmax(dim=1)
        a, rest = best // (J * K), best % (J * K)
        j, k = rest // K, rest % K
        out.append((model.anchors[a] * torch.exp(reg[torch.arange(B, device=device), a, 0, j, k])).cpu().numpy())
    model.train(was)
    return np.concatenate(out)


def percentage_errors(model: CircleRPN, caps: Caps, images: torch.Tensor | None = None) -> np.ndarray:
    """Absolute percentage error of the predicted diameter of each cap, ``(n,)``."""
    images = torch.as_tensor(caps.images) if images is None else images
    return 100 * np.abs(predict_diameters(model, images) - caps.diameters) / caps.diameters


def absolute_percentage_error(model: CircleRPN, caps: Caps, images: torch.Tensor | None = None) -> float:
    return float(np.mean(percentage_errors(model, caps, images)))


def train_for(model: CircleRPN, train: Caps, val: Caps, budget_s: float, batch_size: int = 32, lr: float = 3e-3,
              seed: int = 0, max_epochs: int = 10_000, min_epochs: int = 0, test: Caps | None = None) -> dict:
    """Train one epoch over ``train`` at a time until ``budget_s`` seconds of training (evaluation
    excluded) have passed and at least ``min_epochs`` epochs are done.

    The model is evaluated before training, after every epoch, and once more at the first batch
    that ends past ``budget_s`` (mid-epoch, overshooting the budget by less than one batch), so
    the error at the budget is that of a model that existed then, for a network with long epochs
    as for one with short epochs; reading it off the epochs around the budget would credit the
    long-epoch network with a straight line between two distant points of a convex curve.

    Returns the history: per evaluation the elapsed training time ``time_s``, the epochs done
    ``epoch`` (fractional for the budget's evaluation), the mean absolute percentage error on
    ``val`` (``val_ape``) and the per-cap errors ``val_errors`` and, with ``test``, ``test_errors``
    (arrays, ``(caps,)`` each); ``epochs`` (whole epochs done)."""
    if not (isinstance(budget_s, (int, float)) and math.isfinite(budget_s) and budget_s > 0):
        raise ValueError(f"budget_s must be a positive number of seconds, got {budget_s!r}")
    for name, value, low in (("max_epochs", max_epochs, 1), ("min_epochs", min_epochs, 0)):
        integer(name, value, low=low)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    device = model.anchors.device  # the model's: move it first (CircleRPN(...).to(device))
    sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)  # a timing waits for the GPU
    images = torch.as_tensor(train.images).to(device)
    t = {k: v.to(device) for k, v in targets(train, model.anchors.tolist()).items()}
    held_out = {"val": (val, torch.as_tensor(val.images).to(device))}
    if test is not None:
        held_out["test"] = (test, torch.as_tensor(test.images).to(device))
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    history = {"time_s": [], "epoch": [], "val_ape": [], **{f"{k}_errors": [] for k in held_out}, "epochs": 0}
    n_batches = -(-len(images) // batch_size)

    def evaluate(elapsed: float, epoch: float):
        history["time_s"].append(elapsed)
        history["epoch"].append(epoch)
        for name, (caps, tensor) in held_out.items():
            history[f"{name}_errors"].append(percentage_errors(model, caps, tensor).astype(np.float32))
        history["val_ape"].append(float(history["val_errors"][-1].mean()))

    elapsed, budget_seen = 0.0, False
    # inside a job (thesislib.jobs) the state after each epoch is kept every few minutes, so that a
    # requeued job continues with its training time so far (the budget counts it) and the same numbers
    resume = resume_for("rpn", RESUME_EVERY_S)
    state = resume.load(device) if resume is not None else None
    if state is None:
        evaluate(elapsed, 0)
    else:
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        set_random_state(state["rng"])
        rng.bit_generator.state = state["numpy_rng"]
        elapsed, budget_seen = state["elapsed"], state["budget_seen"]
        history = {k: [e.numpy() for e in v] if k.endswith("_errors") else v for k, v in state["history"].items()}
    for _ in range(history["epochs"], max_epochs):
        order = torch.as_tensor(rng.permutation(len(images)), device=device)
        for b, s in enumerate(range(0, len(images), batch_size)):
            start = time.perf_counter()
            idx = order[s:s + batch_size]
            loss = loss_fn(model, images[idx], {k: v[idx] for k, v in t.items()})
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            sync()
            elapsed += time.perf_counter() - start
            if not budget_seen and elapsed >= budget_s and b < n_batches - 1:  # past the budget mid-epoch
                budget_seen = True
                evaluate(elapsed, history["epochs"] + (b + 1) / n_batches)
                if history["epochs"] >= min_epochs:
                    return history
        history["epochs"] += 1
        budget_seen = budget_seen or elapsed >= budget_s
        evaluate(elapsed, history["epochs"])
        if budget_seen and history["epochs"] >= min_epochs:
            break
        if resume is not None and resume.due():
            resume.save({"model": model.state_dict(), "optimiser": optimiser.state_dict(), "rng": random_state(),
                         "numpy_rng": rng.bit_generator.state, "elapsed": elapsed, "budget_seen": budget_seen,
                         "history": {k: [torch.from_numpy(e) for e in v] if k.endswith("_errors") else v
                                     for k, v in history.items()}}, device)
    return history


def errors_at(history: dict, *, seconds: float | None = None, epoch: int | None = None,
              split: str = "test") -> np.ndarray | None:
    """Per-cap errors of one run on ``split`` after ``seconds`` of training, interpolated linearly
    between the evaluations before and after (``None`` when the run stopped earlier), or after
    ``epoch`` epochs (``None`` when it did fewer). Give exactly one of the two."""
    if (seconds is None) == (epoch is None):
        raise ValueError("give exactly one of seconds and epoch")
    errors = history.get(f"{split}_errors")
    if not errors:
        raise ValueError(f"split must be one the run was evaluated on (val, test); got {split!r}")
    if epoch is not None:
        return errors[history["epoch"].index(epoch)].astype(float) if epoch in history["epoch"] else None
    times = history["time_s"]
    if seconds > times[-1]:
        return None
    k = int(np.searchsorted(times, seconds, side="left"))
    if k == 0 or times[k] == seconds:
        return errors[k].astype(float)
    w = (seconds - times[k - 1]) / (times[k] - times[k - 1])
    return (1 - w) * errors[k - 1].astype(float) + w * errors[k].astype(float)


def p20_curve(histories: list[dict], split: str = "val") -> dict:
    """The 20th percentile over runs of the mean error on ``split`` at each epoch reached by every
    run, against the median over runs of the training time at that epoch."""
    n = min(len(h["time_s"]) for h in histories)
    errors = np.array([[float(np.mean(e)) for e in h[f"{split}_errors"][:n]] for h in histories])
    times = np.array([h["time_s"][:n] for h in histories])
    return {"time_s": np.median(times, axis=0).tolist(), "p20_ape": np.percentile(errors, 20, axis=0).tolist()}


def p20_at(histories: list[dict], seconds: float, split: str = "val") -> float | None:
    """20th percentile over runs of the mean error on ``split`` after exactly ``seconds`` of
    training (interpolated; ``None`` if some run stopped before)."""
    at = [errors_at(h, seconds=seconds, split=split) for h in histories]
    return None if any(a is None for a in at) else float(np.percentile([a.mean() for a in at], 20))


def interleaved_jobs(kinds, channels, runs: int) -> list[tuple[str, int, int]]:
    """``(kind, c, run)`` in the order to train them: run by run and channel by channel, the two
    runs of one ``(c, run)`` back to back, the kind that goes first alternating both from one c to
    the next and, for each c, from one run to the next, so that a change in the machine's load
    falls on both kinds alike rather than on whichever ran last."""
    jobs = []
    for r in range(runs):
        for i, c in enumerate(channels):
            order = list(kinds)[::-1] if (r + i) % 2 else list(kinds)
            jobs += [(kind, c, r) for kind in order]
    return jobs


def rpn_run(spec: dict) -> dict:
    """One run of notebook 05, as a job of :mod:`thesislib.jobs`: a fresh :class:`CircleRPN` of
    ``spec["kind"]`` and ``spec["c"]`` trained by :func:`train_for` for ``spec["budget_s"]``
    seconds and at least ``spec["epochs"]`` epochs on ``spec["n_train"]`` caps drawn from
    ``spec["seed"]``, evaluated on the validation and test caps of ``spec["val_seed"]`` and
    ``spec["test_seed"]`` (:func:`thesislib.spherical.caps.random_caps` with ``spec["reading"]``
    and the settings ``spec["caps"]``), on ``spec["device"]``, chosen where the job runs. Returns
    the history with its per-cap errors stacked (:func:`history_of` restores its shape)."""
    from ..reproducibility import choose_device
    from .caps import random_caps

    caps = lambda n, seed: random_caps(n, np.random.default_rng(seed), reading=spec["reading"], **spec["caps"])
    train, val, test = caps(spec["n_train"], spec["seed"]), caps(spec["n_val"], spec["val_seed"]), caps(
        spec["n_test"], spec["test_seed"])
    torch.manual_seed(spec["seed"])
    model = CircleRPN(spec["kind"], spec["c"]).to(choose_device(spec["device"]))
    history = train_for(model, train, val, spec["budget_s"], seed=spec["seed"], min_epochs=spec["epochs"], test=test)
    return {**{k: history[k] for k in ("time_s", "epoch", "val_ape", "epochs")},
            "val_errors": np.stack(history["val_errors"]), "test_errors": np.stack(history["test_errors"])}


def history_of(result: dict) -> dict:
    """The :func:`train_for` history of an :func:`rpn_run` result (per-cap errors as lists again)."""
    return {**result, "val_errors": list(result["val_errors"]), "test_errors": list(result["test_errors"])}


def planned_runs(params: dict, channels, **cap_settings) -> list:
    """Notebook 05's runs of one setting as jobs, in :func:`interleaved_jobs` order: every model
    and c of ``channels``, ``params["runs"]`` runs each; run r of every model and c has the seed
    ``seed + 1000 r`` and its training caps; ``cap_settings`` (``anywhere``, ``antialias``) change
    the caps of every split."""
    from ..jobs import Job

    spec = lambda kind, c, r: {"kind": kind, "c": int(c), "seed": params["seed"] + 1000 * r,
                               "val_seed": 10_000 + params["seed"], "test_seed": 20_000 + params["seed"],
                               "reading": params["reading"], "caps": dict(cap_settings),
                               **{k: params[k] for k in ("n_train", "n_val", "n_test", "budget_s", "epochs", "device")}}
    return [Job(rpn_run, spec(kind, c, r)) for kind, c, r in interleaved_jobs(KINDS, channels, params["runs"])]


def run_work(spec: dict) -> float:
    """An :func:`rpn_run`'s work in seconds of budget (it also trains at least ``epochs`` epochs and
    evaluates), for ``make plan-full``'s estimates."""
    return float(spec["budget_s"])
