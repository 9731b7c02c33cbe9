"""The describer's step head as configured (``model.net.step_head``, ``step_head_target``) and the
cut of motions into their steps with it: the start head (:mod:`m2l_l2m.models.step_boundaries`),
the kind head (:mod:`m2l_l2m.models.step_kinds`) or both together
(:mod:`m2l_l2m.models.step_kinds_starts`). Every head has ``forward(values, motion, lengths)``,
``cuts(outputs of one motion)`` and ``loss(outputs, starts, kinds, mask)``.
"""

from __future__ import annotations

import torch
from torch import nn

from m2l_l2m.models.step_boundaries import StepStartHead
from m2l_l2m.models.step_kinds import StepKindHead
from m2l_l2m.models.step_kinds_starts import KindStartHead

STEP_HEAD_TARGETS = ("starts", "kinds", "kinds_starts")


def build_step_head(cfg) -> nn.Module | None:  # noqa: ANN001 - M2LConfig (models.m2l imports this module)
    """The describer's step head as ``cfg`` (an :class:`~m2l_l2m.models.m2l.M2LConfig`) asks, or None.

    :raises ValueError: for an unknown ``step_head_target``, or a kind head without ``step_kinds``.
    """
    if not cfg.step_head:
        return None
    if cfg.step_head_target not in STEP_HEAD_TARGETS:
        raise ValueError(f"model.net.step_head_target must be one of {', '.join(STEP_HEAD_TARGETS)}, "
                         f"got {cfg.step_head_target!r}")  # fmt: skip
    reads = (cfg.step_head_input, cfg.motion_features, cfg.encoder_units)  # what the head reads, and how wide
    if cfg.step_head_target == "starts":
        return StepStartHead(cfg.context_size, *reads)
    if cfg.step_kinds < 2:
        raise ValueError(
            f"model.net.step_head_target={cfg.step_head_target} needs the corpus's step kinds, got {cfg.step_kinds}"
        )
    head = StepKindHead if cfg.step_head_target == "kinds" else KindStartHead
    return head(cfg.context_size, cfg.step_kinds, *reads, balanced=cfg.step_kind_balance)


@torch.no_grad()
def head_cuts(encoder: nn.Module, head: nn.Module, motion: torch.Tensor, lengths: torch.Tensor) -> list[list[int]]:
    """Where the step head cuts each of the motions [B, T, F] with [B] lengths: per motion the frames
    where its steps after the first start; ``encoder``: the describer's
    (:class:`~m2l_l2m.models.m2l.MotionEncoder`), ``head``: :func:`build_step_head`'s."""
    _, values, _ = encoder.encode(motion, lengths)
    logits = head(values, motion, lengths)
    return [head.cuts(row[:n]) for row, n in zip(logits, lengths.tolist())]
