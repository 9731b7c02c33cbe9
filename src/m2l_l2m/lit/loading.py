"""A checkpoint's trained LightningModule: the checkpoint names its task, the task its module."""

from __future__ import annotations

from pathlib import Path

import torch

from m2l_l2m.checkpoints import CheckpointError, read_checkpoint_info
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.lit.evaluator_module import EvaluatorModule
from m2l_l2m.lit.l2m_module import L2MModule
from m2l_l2m.lit.l2m_tokens_module import L2MTokensModule
from m2l_l2m.lit.m2l_module import M2LModule
from m2l_l2m.lit.tokenizer_module import TokenizerModule

_DIRECTIONS = {"m2l": "motion-to-language", "l2m": "language-to-motion", "tokenizer": "motion tokenizer",
               "evaluator": "text-motion evaluator"}  # fmt: skip
# each checkpoint task: its LightningModule and the direction it serves
_MODULES: dict[str, tuple[type[SequenceModule], str]] = {
    "m2l": (M2LModule, "m2l"),
    "l2m": (L2MModule, "l2m"),
    "l2m_tokens": (L2MTokensModule, "l2m"),
    "tokenizer": (TokenizerModule, "tokenizer"),
    "evaluator": (EvaluatorModule, "evaluator"),
}


def load_module(path: str | Path, task: str | None = None, device: str | torch.device = "cpu"):  # noqa: ANN201
    """The trained LightningModule of a checkpoint, in eval mode on ``device``.

    :param task: ``"m2l"``, ``"l2m"``, ``"tokenizer"`` or ``"evaluator"`` to require that direction (a
        clear error for another); ``"l2m"`` takes both language-to-motion models (the mixture-density
        one and the token one). A language-to-motion module is loaded without its round-trip describer.
    """
    if task is not None and task not in _DIRECTIONS:
        raise ValueError(f"task must be one of {', '.join(_DIRECTIONS)} (or None), got {task!r}")
    info = read_checkpoint_info(path)
    found = info.get("task")
    if found not in _MODULES:
        raise CheckpointError(f"{path} names an unknown task {found!r}")
    cls, direction = _MODULES[found]
    if task is not None and direction != task:
        raise CheckpointError(
            f"{path} is a {found!r} checkpoint; a {_DIRECTIONS[task]} ({task!r}) checkpoint is needed here"
        )
    extra = {"roundtrip_m2l_ckpt": None} if direction == "l2m" else {}
    if found == "l2m_tokens":
        extra["tokenizer_ckpt"] = None  # the tokenizer's weights are in the checkpoint
    module = cls.load_from_checkpoint(path, map_location=device, weights_only=True, **extra)
    return module.eval().to(device)
