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

from m2l_l2m.models.bigru import bidirectional_gru
from m2l_l2m.models.window_statistics import STATISTICS, WINDOW, window_statistics

SEGMENT_PENALTY = 20.0
"""What each step after the first costs the segmentation, in nats of the frames' log probabilities:
a second kind must explain its frames better by this much to cut the motion. Chosen on the validation
split of ``small_steps`` (seed 0) among 5, 10, 20, 30 and 50: 20 cuts 23 of its 26 motions of several
steps right (5 and 10: 22, 50: 21); below it, a run of a similar kind inside a step (a run read as
a jog for a second) is cut out of it."""
SHORTEST_STEP = 8
"""The fewest frames (10 Hz: 0.8 s) of a step the segmentation makes."""
STEP_HEAD_INPUTS = ("encoder", "frames", "both", "windows")


class FrameGRU(nn.GRU):
    """A step head's own bidirectional GRU over the frames; ``beside_encoder``: its outputs are read
    beside the encoder's (``reads="both"``), else instead of them; ``window`` > 0: the frames' window
    statistics beside both (``reads="windows"``, :func:`~m2l_l2m.models.window_statistics.window_statistics`)."""

    def __init__(self, motion_features: int, units: int, beside_encoder: bool, window: int = 0) -> None:
        super().__init__(motion_features, units, num_layers=2, bidirectional=True, batch_first=True)
        self.beside_encoder, self.window = beside_encoder, window


def frame_reader(reads: str, motion_features: int, units: int) -> FrameGRU | None:
    """A step head's own 2-layer bidirectional GRU over the motion's F ``motion_features`` (``units``
    per direction) where it ``reads="frames"`` (or ``"both"``: beside the encoder's outputs;
    ``"windows"``: beside them and the frames' window statistics); None where it reads the
    describer's encoder outputs alone.

    :raises ValueError: for ``reads`` not in :data:`STEP_HEAD_INPUTS`.
    """
    if reads not in STEP_HEAD_INPUTS:
        raise ValueError(f"model.net.step_head_input must be one of {', '.join(STEP_HEAD_INPUTS)}, got {reads!r}")
    if reads == "encoder":
        return None
    window = WINDOW if reads == "windows" else 0
    return FrameGRU(motion_features, units, beside_encoder=reads != "frames", window=window)


def head_values(
    rnn: FrameGRU | None, values: torch.Tensor, motion: torch.Tensor, lengths: torch.Tensor
) -> torch.Tensor:
    """What a step head reads per frame: the encoder's outputs ``values`` [B, T, C], or with a
    :func:`frame_reader` its outputs [B, T, 2 units] over ``motion`` [B, T, F] with [B] ``lengths``
    (``both``: the two side by side, [B, T, C + 2 units]; ``windows``: and the window statistics of
    the motion's F features, [B, T, C + 2 units + 4F])."""
    if rnn is None:
        return values
    own = bidirectional_gru(rnn, motion, lengths)[0]
    if rnn.window:
        return torch.cat([values, own, window_statistics(motion, lengths, rnn.window)], dim=-1)
    return torch.cat([values, own], dim=-1) if rnn.beside_encoder else own


def head_width(rnn: FrameGRU | None, context_size: int) -> int:
    """The width of what :func:`head_values` gives with ``rnn`` and an encoder of ``context_size``."""
    if rnn is None:
        return context_size
    windows = STATISTICS * rnn.input_size if rnn.window else 0
    return 2 * rnn.hidden_size + (context_size if rnn.beside_encoder else 0) + windows


class StepKindHead(nn.Module):
    """[B, T, K] logits of each frame's step kind (K ``kinds``): read from the describer's encoder
    outputs [B, T, C] (``reads="encoder"``), or from the motion's frames [B, T, F] through a
    bidirectional GRU of its own (``reads="frames"``, ``motion_features`` F and ``units`` per
    direction: :func:`frame_reader`), which shares nothing with the describer; ``balanced``: its
    loss weighs each kind of a batch alike (:func:`step_kind_loss`, ``model.net.step_kind_balance``)."""

    target = "kinds"

    def __init__(
        self, context_size: int, kinds: int, reads: str = "encoder", motion_features: int = 0, units: int = 64,
        balanced: bool = False,
    ) -> None:  # fmt: skip
        super().__init__()
        self.penalty, self.shortest = SEGMENT_PENALTY, SHORTEST_STEP  # the segmentation's settings
        self.balanced = balanced
        self.rnn = frame_reader(reads, motion_features, units)
        width = head_width(self.rnn, context_size)
        self.hidden = nn.Linear(width, width)
        self.out = nn.Linear(width, kinds)

    def forward(self, values: torch.Tensor, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param values: the encoder's outputs [B, T, C]; :param motion: [B, T, F] with [B] ``lengths``."""
        return self.out(torch.tanh(self.hidden(head_values(self.rnn, values, motion, lengths))))

    def cuts(self, logits: torch.Tensor) -> list[int]:
        """The cuts of one motion from its logits [T, K] (:func:`segment_cuts` at the head's
        ``shortest`` and ``penalty``)."""
        log_probs = torch.log_softmax(logits.float(), dim=-1).cpu().numpy()
        return segment_cuts(log_probs, self.shortest, self.penalty)

    def loss(self, logits: torch.Tensor, starts: torch.Tensor, kinds: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """:func:`step_kind_loss` of logits [B, T, K] against ``kinds`` [B, T] (``starts`` and ``mask`` unused)."""
        return step_kind_loss(logits, kinds, self.balanced)


def step_kind_loss(logits: torch.Tensor, kinds: torch.Tensor, balanced: bool = False) -> torch.Tensor:
    """Cross entropy of the frames' kinds: logits [B, T, K], kinds [B, T] (the kind's index, -1 at
    padding and at frames without a known kind); 0 where no frame has one. ``balanced``: the mean
    over the kinds the batch has of each kind's mean over its frames, so that the few frames of a
    short step (a push, a turn) weigh as much as a long walk's."""
    known = kinds >= 0
    if not bool(known.any()):
        return logits.sum() * 0.0
    losses = nn.functional.cross_entropy(logits[known].float(), kinds[known], reduction="none")
    if not balanced:
        return losses.mean()
    present, index = torch.unique(kinds[known], return_inverse=True)
    per_kind = losses.new_zeros(len(present)).index_add_(0, index, losses)
    return (per_kind / torch.bincount(index, minlength=len(present)).to(losses)).mean()


def segment_cuts(
    log_probs: np.ndarray,
    shortest: int = SHORTEST_STEP,
    penalty: float = SEGMENT_PENALTY,
    cut_scores: np.ndarray | None = None,
) -> list[int]:
    """The frames where a motion's steps after the first start: the segmentation of its T frames into
    runs of at least ``shortest`` frames, each of one kind, that maximises the frames' log
    probabilities [T, K] of their run's kind less ``penalty`` per run, plus ``cut_scores`` [T] at the
    first frame of each run after the first where given (dynamic programming, O(T^2 K)).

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
    bonus = np.zeros(frames + 1)
    if cut_scores is not None:
        bonus[1:frames] = np.asarray(cut_scores, dtype=np.float64)[1:frames]
    for end in range(shortest, frames + 1):
        starts = np.arange(0, end - shortest + 1)
        scores = best[starts] + (totals[end] - totals[starts]).max(axis=1) - penalty + bonus[starts]
        k = int(np.argmax(scores))
        best[end], previous[end] = scores[k], starts[k]
    cuts, end = [], frames
    while end > 0:
        end = int(previous[end])
        if end > 0:
            cuts.append(end)
    return sorted(cuts)
