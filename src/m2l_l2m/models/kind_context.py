"""The describer's context told which kinds its step head reads (``model.net.step_kind_context``): the
head's kind probabilities averaged over the motion's frames, projected into the context and added
to it, so that the decoder of a piece that the head reads as ``pushed`` is told so, where the
encoder's final states alone can blur a short step into its neighbour's gait. The head's outputs
are detached: it learns from its own loss only, and the words' loss teaches the projection.
"""

from __future__ import annotations

import torch
from torch import nn


class KindContext(nn.Module):
    """context [B, C] + W p, p [B, K] the mean over real frames of the head's softmax over K ``kinds``.

    W and its bias start at zero, so an untrained projection leaves the context as the encoder
    gives it, and making it draws nothing from the random stream: the rest of the describer starts
    as it would without it, and a comparison on one seed differs by the context alone.
    """

    def __init__(self, kinds: int, context_size: int) -> None:
        super().__init__()
        self.kinds = kinds
        self.weight = nn.Parameter(torch.zeros(context_size, kinds))
        self.bias = nn.Parameter(torch.zeros(context_size))

    def forward(self, context: torch.Tensor, head_outputs: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """:param context: [B, C]; :param head_outputs: [B, T, K] kind logits (or [B, T, K + 1]: the
        start logit last, unused); :param mask: [B, T], True at real frames. :returns: [B, C]."""
        mean = mean_kinds(head_outputs[..., : self.kinds], mask).to(context)
        return context + nn.functional.linear(mean, self.weight, self.bias)


def mean_kinds(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The mean over each motion's real frames of the softmax of its kind ``logits`` [B, T, K]
    (detached), [B, K]; ``mask`` [B, T] True at real frames.

    >>> mean_kinds(torch.tensor([[[0.0, 0.0], [9.0, -9.0]]]), torch.tensor([[True, False]]))
    tensor([[0.5000, 0.5000]])
    """
    weights = mask.to(logits.dtype)[..., None]
    probabilities = torch.softmax(logits.detach().float(), dim=-1) * weights
    return probabilities.sum(1) / weights.sum(1).clamp(min=1.0)
