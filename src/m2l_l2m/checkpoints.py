"""Finding and opening checkpoints: a file as given, or a training run's folder; read without
unpickling code (``weights_only``), so that opening a shared checkpoint never runs anything."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import torch


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, unreadable, of the other direction, mismatched data."""


def load_plain_checkpoint(path: str | Path) -> dict[str, Any]:
    """The checkpoint's contents, read with ``torch.load(weights_only=True)``: tensors, numbers,
    strings, lists and dicts only. A file that needs anything else (a pickled object, code) is
    refused, never executed."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        globals_ = [line.strip() for line in str(err).splitlines() if "unsupported global" in line.lower()]
        if not globals_:
            raise CheckpointError(f"cannot read checkpoint {path}: not a torch checkpoint, or damaged") from err
        raise CheckpointError(
            f"{path} is not a plain checkpoint of this project (it holds more than tensors, numbers, strings, "
            f"lists and dicts; refused without running it): {globals_[0]}"
        ) from err
    except Exception as err:  # torch raises many kinds for a damaged file
        raise CheckpointError(f"cannot read checkpoint {path}: {type(err).__name__}: {err}") from err
    if not isinstance(checkpoint, dict):
        raise CheckpointError(f"{path} is not a checkpoint of m2l-train (not a dictionary)")
    return checkpoint


def resolve_checkpoint_path(path: str | Path) -> Path:
    """A checkpoint file as given, or for a run folder of ``m2l-train`` its best checkpoint (from
    ``metrics.json``), else its ``checkpoints/last.ckpt``."""
    path = Path(path)
    if not path.is_dir():
        return path
    metrics = path / "metrics.json"
    if metrics.is_file():
        best = json.loads(metrics.read_text()).get("best_checkpoint")
        if best and Path(best).is_file():
            return Path(best)
    return path / "checkpoints" / "last.ckpt"
