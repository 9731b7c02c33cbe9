"""Where a motion's next step starts, read by the describer's own encoder (``model.net.step_head``):
a per-frame logit over the encoder's outputs, trained on the synthetic meta's step spans, and the
cut of a motion into its steps from it. A describer that finds the steps itself can describe them
one at a time (:mod:`m2l_l2m.decoding.segment_describe`); the step reader that scores descriptions
(:mod:`m2l_l2m.metrics.step_reader`) is not used. The other head, a kind per frame, is
:mod:`m2l_l2m.models.step_kinds`, the two together :mod:`m2l_l2m.models.step_kinds_starts`;
:mod:`m2l_l2m.models.step_heads` makes the configured one and cuts motions with any.
"""

from __future__ import annotations

import torch
from torch import nn

from m2l_l2m.models.step_kinds import frame_reader, head_values, head_width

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
        self.rnn = frame_reader(reads, motion_features, units)
        width = head_width(self.rnn, context_size)
        self.hidden = nn.Linear(width, width)
        self.out = nn.Linear(width, 1)

    def forward(self, values: torch.Tensor, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param values: the encoder's outputs [B, T, C]; :param motion: [B, T, F] with [B] ``lengths``."""
        return self.out(torch.tanh(self.hidden(head_values(self.rnn, values, motion, lengths))))[..., 0]

    def cuts(self, logits: torch.Tensor) -> list[int]:
        """The cuts of one motion from its logits [T] (:func:`step_cuts` of their probabilities)."""
        return step_cuts(torch.sigmoid(logits))

    def loss(self, logits: torch.Tensor, starts: torch.Tensor, kinds: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """:func:`step_start_loss` of logits [B, T] against the 0/1 ``starts`` [B, T] (``kinds`` unused)."""
        return step_start_loss(logits, starts, mask)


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
