"""Which step each frame of a motion belongs to, read by the describer's own encoder
(``model.net.step_head``, ``step_head_target=kinds``): per frame the logits of the step's kind,
trained on every frame of every training motion (the synthetic meta's kinds and spans), and a
motion's cut into its steps where the best segmentation into runs of one kind changes kind.

Where the start head (:mod:`m2l_l2m.models.step_boundaries`) learns from 3 frames at each boundary
of the motions of several steps, this head learns each kind from all the frames that show it, in
motions of one action too, so a boundary between two kinds it has not seen side by side is still
a change of kind. The step reader that scores descriptions (:mod:`m2l_l2m.metrics.step_reader`) is
not used.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

SEGMENT_PENALTY = 20.0
"""What each step after the first costs the segmentation, in nats of the frames' log probabilities:
a second kind must explain its frames better by this much to cut the motion. Chosen on the validation
split of ``small_steps`` (seed 0) among 5, 10, 20, 30 and 50: 20 cuts 23 of its 26 motions of several
steps right (5 and 10: 22, 50: 21); below it, a run of a similar kind inside a step (a run read as
a jog for a second) is cut out of it."""
SHORTEST_STEP = 8
"""The fewest frames (10 Hz: 0.8 s) of a step the segmentation makes."""


class StepKindHead(nn.Module):
    """[B, T, K] logits of each frame's step kind (K ``kinds``) from the encoder's outputs [B, T, C]."""

    target = "kinds"

    def __init__(self, context_size: int, kinds: int) -> None:
        super().__init__()
        self.penalty, self.shortest = SEGMENT_PENALTY, SHORTEST_STEP  # the segmentation's settings
        self.hidden = nn.Linear(context_size, context_size)
        self.out = nn.Linear(context_size, kinds)

    def forward(self, values: torch.Tensor, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param values: the encoder's outputs [B, T, C] (``motion`` and ``lengths`` unused: the
        start head's signature)."""
        return self.out(torch.tanh(self.hidden(values)))

    def cuts(self, logits: torch.Tensor) -> list[int]:
        """The cuts of one motion from its logits [T, K] (:func:`segment_cuts` at the head's
        ``shortest`` and ``penalty``)."""
        log_probs = torch.log_softmax(logits.float(), dim=-1).cpu().numpy()
        return segment_cuts(log_probs, self.shortest, self.penalty)


def step_kind_loss(logits: torch.Tensor, kinds: torch.Tensor) -> torch.Tensor:
    """Cross entropy of the frames' kinds: logits [B, T, K], kinds [B, T] (the kind's index, -1 at
    padding and at frames without a known kind); 0 where no frame has one."""
    known = kinds >= 0
    if not bool(known.any()):
        return logits.sum() * 0.0
    return nn.functional.cross_entropy(logits[known].float(), kinds[known])


def segment_cuts(log_probs: np.ndarray, shortest: int = SHORTEST_STEP, penalty: float = SEGMENT_PENALTY) -> list[int]:
    """The frames where a motion's steps after the first start: the segmentation of its T frames into
    runs of at least ``shortest`` frames, each of one kind, that maximises the frames' log
    probabilities [T, K] of their run's kind less ``penalty`` per run (dynamic programming, O(T^2 K)).

    >>> lp = np.log(np.array([[0.9, 0.1]] * 10 + [[0.1, 0.9]] * 10))
    >>> segment_cuts(lp)
    [10]
    """
    frames = log_probs.shape[0]
    if frames < 2 * shortest:
        return []
    totals = np.concatenate([np.zeros((1, log_probs.shape[1])), np.cumsum(log_probs, axis=0)])
    best = np.full(frames + 1, -np.inf)
    best[0] = 0.0
    previous = np.zeros(frames + 1, dtype=np.int64)
    for end in range(shortest, frames + 1):
        starts = np.arange(0, end - shortest + 1)
        scores = best[starts] + (totals[end] - totals[starts]).max(axis=1) - penalty
        k = int(np.argmax(scores))
        best[end], previous[end] = scores[k], starts[k]
    cuts, end = [], frames
    while end > 0:
        end = int(previous[end])
        if end > 0:
            cuts.append(end)
    return sorted(cuts)
