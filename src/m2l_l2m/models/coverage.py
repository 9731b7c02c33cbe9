"""Coverage for the describer's output (after Tu et al. 2016 and See et al. 2017): two numbers that
tell the output layer whether what the attention looks at now has been described already.

A describer with attention that stops after the first step of a motion of several already looks at
the next step where it ends the sentence (docs/steps.md, "Where the describer looks when it
stops"); what it cannot tell from the attended vector alone is that those frames are new. With
``C`` [T] the attention weights of the words before (summed), frame j counts as covered by
``1 - exp(-C_j * n)`` (n the motion's real steps: a step of even attention over the motion covers
each frame by 0.63), and the output layer reads

- ``overlap``: how much of the current attention falls on covered frames (See et al.'s coverage
  loss term), low when the decoder looks at something new;
- ``remaining``: the mean share of the motion's frames still uncovered after this word.
"""

from __future__ import annotations

import torch

COVERAGE_FEATURES = 2


def covered(attention_sum: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """How covered each frame is, in [0, 1): summed weights [..., T] and a mask that broadcasts
    to them ([N, T], or [B, 1, T] over the words) -> [..., T], zero at padded frames."""
    frames = mask.sum(-1, keepdim=True).to(attention_sum)
    return (1 - torch.exp(-attention_sum * frames)) * mask


def _features(weights: torch.Tensor, before: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """[..., T] current weights and the sum of the earlier ones (``mask`` as :func:`covered`'s) ->
    [..., 2] (overlap, remaining)."""
    overlap = (weights * covered(before, mask)).sum(-1)
    remaining = ((1 - covered(before + weights, mask)) * mask).sum(-1) / mask.sum(-1).clamp(min=1)
    return torch.stack([overlap, remaining], dim=-1)


def coverage_features(weights: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Teacher forcing: attention weights [B, L, T] of every word and the memory's mask [B, T] ->
    [B, L, 2], word t's coverage from the weights of words 0..t-1."""
    before = torch.cumsum(weights, dim=1) - weights
    return _features(weights, before, mask.unsqueeze(1))


def coverage_step(
    weights: torch.Tensor, attention_sum: torch.Tensor, mask: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """One decoding step: the current weights [N, T], the earlier words' sum [N, T], the mask
    [N, T] -> (features [N, 2], the sum including this word [N, T])."""
    return _features(weights, attention_sum, mask), attention_sum + weights
