"""Finding and opening checkpoints: a file as given, or a training run's folder; read without
unpickling code (``weights_only``), so that opening a shared checkpoint never runs anything."""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from lightning.fabric.plugins.io.torch_io import TorchCheckpointIO

from m2l_l2m.errors import M2LError


class CheckpointError(M2LError, ValueError):
    """A checkpoint that cannot be used: missing, unreadable, of the other direction, mismatched data."""


def load_plain_checkpoint(path: str | Path, map_location: Any = "cpu") -> dict[str, Any]:
    """The checkpoint's contents, read with ``torch.load(weights_only=True)``: tensors, numbers,
    strings, lists and dicts only. A file that needs anything else (a pickled object, code) is
    refused, never executed."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        checkpoint = torch.load(path, map_location=map_location, weights_only=True)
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


def read_checkpoint_info(path: str | Path) -> dict[str, Any]:
    """The ``m2l_l2m`` entry of a checkpoint (its task), with clear errors for unusable files."""
    path = Path(path)
    checkpoint = load_plain_checkpoint(path)
    info = checkpoint.get("m2l_l2m")
    if not info:
        raise CheckpointError(f"{path} is not a checkpoint of m2l-train (it has no 'm2l_l2m' entry)")
    return info


class SafeCheckpointIO(TorchCheckpointIO):
    """The trainer's checkpoint reader and writer: reads only plain checkpoints (as
    :func:`load_plain_checkpoint`, so that resuming from a shared ``last.ckpt`` never runs code) and
    writes a local checkpoint to a temporary file in the same folder, flushed to disk, then renamed
    over the old one: a run killed while writing leaves the previous checkpoint whole."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path: Any, storage_options: Any | None = None) -> None:
        if "://" in str(path):
            return super().save_checkpoint(checkpoint, path, storage_options)
        if storage_options is not None:
            raise TypeError(f"{type(self).__name__} takes no storage_options")
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(f".{target.name}.partial{os.getpid()}")
        try:
            with open(partial, "wb") as f:
                torch.save(checkpoint, f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)

    def load_checkpoint(
        self, path: Any, map_location: Callable | Any = None, weights_only: bool | None = None
    ) -> dict[str, Any]:
        if "://" in str(path):
            return super().load_checkpoint(path, map_location=map_location, weights_only=True)
        return load_plain_checkpoint(path, map_location=map_location if map_location is not None else "cpu")
