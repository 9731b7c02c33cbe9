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


_DIRECTIONS = {"m2l": "motion-to-language", "l2m": "language-to-motion", "tokenizer": "motion tokenizer",
               "evaluator": "text-motion evaluator"}  # fmt: skip
# each checkpoint task: its LightningModule (module, class) and the direction it serves
_MODULES = {
    "m2l": ("m2l_l2m.lit.m2l_module", "M2LModule", "m2l"),
    "l2m": ("m2l_l2m.lit.l2m_module", "L2MModule", "l2m"),
    "l2m_tokens": ("m2l_l2m.lit.l2m_tokens_module", "L2MTokensModule", "l2m"),
    "tokenizer": ("m2l_l2m.lit.tokenizer_module", "TokenizerModule", "tokenizer"),
    "evaluator": ("m2l_l2m.lit.evaluator_module", "EvaluatorModule", "evaluator"),
}


def checkpoint_direction(task: str | None) -> str | None:
    """The direction (``m2l``, ``l2m`` or ``tokenizer``) that a checkpoint task serves; None if unknown."""
    return _MODULES[task][2] if task in _MODULES else None


def load_module(path: str | Path, task: str | None = None, device: str | torch.device = "cpu"):  # noqa: ANN201
    """The trained LightningModule of a checkpoint, in eval mode on ``device``.

    :param task: ``"m2l"``, ``"l2m"`` or ``"tokenizer"`` to require that direction (a clear error for
        another); ``"l2m"`` takes both language-to-motion models (the mixture-density one and the
        token one). A language-to-motion module is loaded without its round-trip describer.
    """
    import importlib

    if task is not None and task not in _DIRECTIONS:
        raise ValueError(f"task must be one of {', '.join(_DIRECTIONS)} (or None), got {task!r}")
    info = read_checkpoint_info(path)
    found = info.get("task")
    if found not in _MODULES:
        raise CheckpointError(f"{path} names an unknown task {found!r}")
    module_name, class_name, direction = _MODULES[found]
    if task is not None and direction != task:
        raise CheckpointError(
            f"{path} is a {found!r} checkpoint; a {_DIRECTIONS[task]} ({task!r}) checkpoint is needed here"
        )
    cls = getattr(importlib.import_module(module_name), class_name)
    extra = {"roundtrip_m2l_ckpt": None} if direction == "l2m" else {}
    if found == "l2m_tokens":
        extra["tokenizer_ckpt"] = None  # the tokenizer's weights are in the checkpoint
    module = cls.load_from_checkpoint(path, map_location=device, weights_only=True, **extra)
    return module.eval().to(device)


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
