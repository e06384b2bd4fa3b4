"""What the training loops share: the device of a model, a step timed to its end, parameter counts,
the warm-up-then-cosine learning rate, and training state kept on disk so that a job killed midway
(preempted, timed out) continues where it stopped instead of starting again.

The loops themselves stay apart (the detector's SGD with warm-up, the relationship modules'
AdamW, the distance module's two stages, the RPN's time budget): their budgets and best-epoch
rules really differ. What they do alike lives here:

- :func:`device_of` -- where a model's parameters are;
- :func:`synchronise` -- wait for a CUDA device's queued work, so that a step's time is its own;
- :func:`parameter_count` -- trainable parameters;
- :func:`warm_up_cosine` -- a linear warm-up over the first share of the iterations, then a
  cosine decay to zero, as a ``LambdaLR``;
- :class:`Resume` -- a training loop's state (model, optimiser, schedule, random generators of the
  CPU and of the GPUs, :func:`random_state`; its history) written atomically every ``every_s``
  seconds to one file and read back when the loop starts again; :func:`resume_for` gives the file
  of the job that is running (:func:`thesislib.jobs.current_folder`), or ``None`` outside a job,
  and :func:`thesislib.jobs.execute` deletes it once the job's output folder is written (a job
  killed after its training but before its folder trains its last iterations again, to the same
  numbers).

A resumed loop gives the same numbers as one that was never stopped (``tests/test_training.py``).
"""

from __future__ import annotations

import io
import math
import time
from pathlib import Path

import torch

from .results import atomic_write_bytes

# the thresholds a loop's caller chooses among on validation data (detection scores, edge
# probabilities): 0.05, 0.10, ..., 0.95
VALIDATION_THRESHOLDS = tuple(round(0.05 * k, 2) for k in range(1, 20))

__all__ = ["Resume", "device_of", "parameter_count", "random_state", "resume_for", "set_random_state", "synchronise",
           "warm_up_cosine"]


def device_of(model: torch.nn.Module) -> torch.device:
    """The device of ``model``'s first parameter (the CPU for a model without parameters)."""
    return next((p.device for p in model.parameters()), torch.device("cpu"))


def synchronise(device) -> None:
    """Wait until ``device`` (a CUDA one) has run what was queued; nothing on a CPU."""
    device = torch.device(device)
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def parameter_count(model: torch.nn.Module) -> int:
    """The number of trainable parameters of ``model``."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def random_state() -> dict:
    """torch's global random generators: the CPU's and, where CUDA is in use, every GPU's (the
    detector's samplers draw from the generator of the device they run on)."""
    return {"cpu": torch.get_rng_state(),
            "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_initialized() else []}


def set_random_state(state: dict) -> None:
    """The generators of :func:`random_state` back as they were."""
    torch.set_rng_state(state["cpu"])
    if state["cuda"]:
        torch.cuda.set_rng_state_all(state["cuda"])


def warm_up_cosine(optimiser: torch.optim.Optimizer, iterations: int, warm_up: float):
    """A ``LambdaLR``: the rate rises linearly over the first ``warm_up`` share of ``iterations``
    (at least one), then decays along a cosine to zero at ``iterations``."""
    warm = max(1, int(round(iterations * warm_up)))
    return torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda t: (t + 1) / warm if t < warm else
        0.5 * (1 + math.cos(math.pi * (t - warm) / max(1, iterations - warm))))


class Resume:
    """A training loop's state in the file ``path``: :meth:`due` says when it is time to
    :meth:`save` again (every ``every_s`` seconds of training), :meth:`load` reads it back when the
    loop starts (``None`` when there is nothing, or nothing whole, to read), :meth:`clear` deletes it. Lists the caller fills during training (a learning curve) are registered
    with :meth:`keep`: they are saved with the state and refilled in place when it is loaded.

    The file is written to a temporary name beside it and renamed, so a kill leaves the previous
    state whole; it holds tensors and plain values only and is read with ``weights_only=True``.
    :meth:`save` records the kind of device and the thread count, and :meth:`load` refuses a state
    saved elsewhere. ``every_s``: the loops save at the first step (or epoch) that ends that long
    after the last save."""

    def __init__(self, path, every_s: float = 300.0):
        self.path, self.every_s = Path(path), float(every_s)
        self._last, self._kept = time.monotonic(), {}

    def keep(self, **lists: list) -> "Resume":
        self._kept.update(lists)
        return self

    def due(self) -> bool:
        return time.monotonic() - self._last >= self.every_s

    def save(self, state: dict, device=None) -> None:
        buffer = io.BytesIO()
        torch.save({**state, "kept": {k: list(v) for k, v in self._kept.items()}, "where": _where(device)}, buffer)
        atomic_write_bytes(self.path, buffer.getvalue())
        self._last = time.monotonic()

    def load(self, device=None) -> dict | None:
        """The saved state, or ``None``: nothing saved, a damaged file, or a state saved on another
        kind of device or with another number of threads (its numbers would not be those of an
        uninterrupted run here), when training starts again from the beginning."""
        if not self.path.is_file():
            return None
        try:
            state = torch.load(self.path, weights_only=True)
        except Exception as error:  # a file from an older torch, or damaged: start again
            print(f"{self.path}: not resumable ({type(error).__name__}); training from the start")
            return None
        if state.pop("where", None) != _where(device):
            print(f"{self.path}: saved on another device or thread count; training from the start")
            return None
        for name, values in state.pop("kept", {}).items():
            if name in self._kept:
                self._kept[name][:] = values
        return state

    def clear(self) -> None:
        self.path.unlink(missing_ok=True)


def _where(device) -> list:
    return [torch.device(device if device is not None else "cpu").type, torch.get_num_threads()]


def resume_for(name: str, every_s: float = 300.0) -> Resume | None:
    """The :class:`Resume` file ``name`` of the job running in this process, beside its output
    folder (``.<folder>.<name>.resume.pt``), or ``None`` outside a job."""
    from .jobs import current_folder

    folder = current_folder()
    return None if folder is None else Resume(folder.parent / f".{folder.name}.{name}.resume.pt", every_s)
