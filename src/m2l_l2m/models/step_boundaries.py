"""Where a motion's next step starts, read by the describer's own encoder (``model.net.step_head``):
a per-frame logit over the encoder's outputs, trained on the synthetic meta's step spans, and the
cut of a motion into its steps from it. A describer that finds the steps itself can describe them
one at a time (:mod:`m2l_l2m.decoding.segment_describe`); the step reader that scores descriptions
(:mod:`m2l_l2m.metrics.step_reader`) is not used. The other head, a kind per frame, is
:mod:`m2l_l2m.models.step_kinds`; :func:`build_step_head` makes the configured one and
:func:`head_cuts` cuts motions with either.
"""

from __future__ import annotations

import torch
from torch import nn

from m2l_l2m.models.bigru import bidirectional_gru
from m2l_l2m.models.step_kinds import StepKindHead

STEP_HEAD_TARGETS = ("starts", "kinds")

STEP_HEAD_INPUTS = ("encoder", "frames")
STEP_START_WIDTH = 1
"""Frames either side of a true step start that count as a start in training (10 Hz: +-0.1 s)."""
STEP_POSITIVE_WEIGHT = 10.0
"""The weight of a start frame in the loss: about 3 frames of 80 in a motion of two steps are starts."""


class StepStartHead(nn.Module):
    """[B, T] logits that a step after the first starts at each frame: read from the describer's
    encoder outputs [B, T, C] (``reads="encoder"``), or from the motion's frames [B, T, F] through
    a bidirectional GRU of its own (``reads="frames"``, ``motion_features`` F and ``units`` per
    direction), which shares nothing with the describer."""

    target = "starts"

    def __init__(self, context_size: int, reads: str = "encoder", motion_features: int = 0, units: int = 64) -> None:
        super().__init__()
        if reads not in STEP_HEAD_INPUTS:
            raise ValueError(f"model.net.step_head_input must be one of {', '.join(STEP_HEAD_INPUTS)}, got {reads!r}")
        self.rnn = (
            nn.GRU(motion_features, units, num_layers=2, bidirectional=True, batch_first=True)
            if reads == "frames"
            else None
        )
        width = 2 * units if self.rnn is not None else context_size
        self.hidden = nn.Linear(width, width)
        self.out = nn.Linear(width, 1)

    def forward(self, values: torch.Tensor, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param values: the encoder's outputs [B, T, C]; :param motion: [B, T, F] with [B] ``lengths``."""
        if self.rnn is not None:
            values = bidirectional_gru(self.rnn, motion, lengths)[0]
        return self.out(torch.tanh(self.hidden(values)))[..., 0]

    def cuts(self, logits: torch.Tensor) -> list[int]:
        """The cuts of one motion from its logits [T] (:func:`step_cuts` of their probabilities)."""
        return step_cuts(torch.sigmoid(logits))


def build_step_head(cfg) -> nn.Module | None:  # noqa: ANN001 - M2LConfig (models.m2l imports this module)
    """The describer's step head as ``cfg`` (an :class:`~m2l_l2m.models.m2l.M2LConfig`) asks, or None.

    :raises ValueError: for an unknown ``step_head_target``, or ``kinds`` without ``step_kinds``.
    """
    if not cfg.step_head:
        return None
    if cfg.step_head_target not in STEP_HEAD_TARGETS:
        raise ValueError(f"model.net.step_head_target must be one of {', '.join(STEP_HEAD_TARGETS)}, "
                         f"got {cfg.step_head_target!r}")  # fmt: skip
    if cfg.step_head_target == "kinds":
        if cfg.step_kinds < 2:
            raise ValueError(f"model.net.step_head_target=kinds needs the corpus's step kinds, got {cfg.step_kinds}")
        return StepKindHead(cfg.context_size, cfg.step_kinds)
    return StepStartHead(cfg.context_size, cfg.step_head_input, cfg.motion_features, cfg.encoder_units)


@torch.no_grad()
def head_cuts(encoder: nn.Module, head: nn.Module, motion: torch.Tensor, lengths: torch.Tensor) -> list[list[int]]:
    """Where the step head cuts each of the motions [B, T, F] with [B] lengths: per motion the frames
    where its steps after the first start; ``encoder``: the describer's
    (:class:`~m2l_l2m.models.m2l.MotionEncoder`), ``head``: :func:`build_step_head`'s."""
    _, values, _ = encoder.encode(motion, lengths)
    logits = head(values, motion, lengths)
    return [head.cuts(row[:n]) for row, n in zip(logits, lengths.tolist())]


def widened(starts: torch.Tensor, width: int = STEP_START_WIDTH) -> torch.Tensor:
    """[B, T] 0/1 start frames -> the same with each start spread over ``width`` frames either side."""
    if width == 0:
        return starts
    kernel = torch.ones(1, 1, 2 * width + 1, dtype=starts.dtype, device=starts.device)
    return (nn.functional.conv1d(starts[:, None], kernel, padding=width)[:, 0] > 0).to(starts.dtype)


def step_start_loss(logits: torch.Tensor, starts: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Weighted binary cross entropy over the real frames: logits and 0/1 starts [B, T] (widened by
    :func:`widened`), mask [B, T] True at real frames."""
    target = widened(starts)
    weight = torch.where(target > 0, STEP_POSITIVE_WEIGHT, 1.0) * mask
    losses = nn.functional.binary_cross_entropy_with_logits(logits, target, reduction="none")
    return (losses * weight).sum() / weight.sum().clamp(min=1)


def step_cuts(probabilities: torch.Tensor, threshold: float = 0.5, shortest: int = 8) -> list[int]:
    """The frames where a motion's steps after the first start, from the head's probabilities [T]:
    each run of frames above ``threshold`` gives its most probable frame; a cut that would leave a
    piece shorter than ``shortest`` frames (0.8 s) is dropped (the weaker of two close ones).

    >>> step_cuts(torch.tensor([0.0] * 10 + [0.6, 0.9, 0.7] + [0.0] * 10))
    [11]
    """
    above = (probabilities > threshold).tolist()
    candidates, t = [], 0
    while t < len(above):
        if above[t]:
            end = t
            while end + 1 < len(above) and above[end + 1]:
                end += 1
            candidates.append(t + int(probabilities[t : end + 1].argmax()))
            t = end + 1
        else:
            t += 1
    cuts: list[int] = []
    for cut in sorted(candidates, key=lambda c: -float(probabilities[c])):
        bounds = sorted([0, *cuts, cut, len(above)])
        if all(b - a >= shortest for a, b in zip(bounds, bounds[1:])):
            cuts.append(cut)
    return sorted(cuts)
