"""Trained weights kept on disk beside what they were trained from, written atomically and
checked when read (the detector cache and the relationship-model cache of notebooks 03 and 09).

A folder holds ``<name>.pt`` (a state dict, read with ``weights_only=True``) and ``info.json``,
written last, with the checkpoint's size and sha256: a folder without ``info.json`` is
incomplete, and a checkpoint that disagrees with it is not served.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import torch

from ..results import atomic_write_bytes, atomic_write_text


def sha256_of(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _atomic_save(state: dict, path: Path) -> None:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def save_checkpoint(folder, name: str, model: torch.nn.Module, info: dict) -> dict:
    """``model``'s weights (on the CPU) as ``folder/<name>.pt``, then ``info`` with their size and
    checksum as ``folder/info.json``; returns that info."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    weights = folder / f"{name}.pt"
    _atomic_save({k: v.cpu() for k, v in model.state_dict().items()}, weights)
    info = {**info, "bytes": weights.stat().st_size, "sha256": sha256_of(weights)}
    atomic_write_text(folder / "info.json", json.dumps(info, indent=1) + "\n")
    return info


def load_checkpoint(folder, name: str, model: torch.nn.Module) -> tuple[torch.nn.Module | None, dict | str]:
    """``(model, info)`` with the weights of a complete, intact folder loaded into ``model``, else
    ``(None, reason)``: ``"not trained yet"`` or a checksum failure."""
    folder = Path(folder)
    info_path, weights = folder / "info.json", folder / f"{name}.pt"
    if not info_path.is_file() or not weights.is_file():
        return None, "not trained yet"
    info = json.loads(info_path.read_text())
    if weights.stat().st_size != info["bytes"] or sha256_of(weights) != info["sha256"]:
        return None, f"{weights} fails its checksum in info.json; training again"
    model.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True))
    return model, info
