"""The W sampled motions of an input ordered by consensus (minimum Bayes risk): first the motion
nearest to the others, so that a draw that wanders (a step the sentence does not name, written
into one sample and not into the rest) falls back, whatever its log probability.

Drawing more candidates than the W motions kept (``generation.candidates``) gives the consensus
more draws to agree with, as minimum Bayes risk decoding does with its sample.

A motion is described by each feature's mean and standard deviation over its frames and by its
duration in seconds; two motions' distance is the Euclidean distance of their descriptions, and
a motion's risk is its summed distance to the other W - 1 of its input.
"""

from __future__ import annotations

import torch

from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult
from m2l_l2m.metrics.motion_stats import RATE_HZ  # a generated motion's frames per second


def motion_descriptions(frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Frames [N, W, T, F] (the active flag dropped) of [N, W] lengths -> [N, W, 2F + 1]: each
    feature's mean and standard deviation over a motion's real frames, then its duration in s."""
    mask = (torch.arange(frames.shape[2], device=frames.device) < lengths[..., None]).to(frames.dtype)
    count = mask.sum(-1, keepdim=True).clamp(min=1)  # [N, W, 1]
    mean = (frames * mask[..., None]).sum(2) / count
    spread = (((frames - mean[:, :, None]) ** 2) * mask[..., None]).sum(2) / count
    return torch.cat([mean, spread.sqrt(), lengths[..., None].to(frames.dtype) / RATE_HZ], dim=-1)


def consensus_order(frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """[N, W] indices of each input's W motions (frames [N, W, T, F], lengths [N, W]), the
    smallest summed distance to the others first (ties in the original order)."""
    described = motion_descriptions(frames, lengths)
    risk = torch.cdist(described, described).sum(-1)  # [N, W]
    return torch.sort(risk, dim=-1, stable=True).indices


def by_consensus(result: SampledBeamResult, keep: int | None = None) -> SampledBeamResult:
    """``result`` with each input's W motions reordered by :func:`consensus_order` (frames with the
    active flag last; scores and finished move with their motions), the first ``keep`` of them
    (all W when None), so that W candidates drawn give ``keep`` motions [B, keep, ...].

    :raises ValueError: when ``keep`` is not in 1..W.
    """
    width = result.lengths.shape[1]
    if keep is not None and not 1 <= keep <= width:
        raise ValueError(f"keep must be in 1..{width} (the motions drawn), got {keep}")
    order = consensus_order(result.frames[..., :-1], result.lengths)[:, :keep]

    def pick(values: torch.Tensor) -> torch.Tensor:
        index = order.view(*order.shape, *([1] * (values.dim() - 2))).expand(*order.shape, *values.shape[2:])
        return torch.gather(values, 1, index)

    return SampledBeamResult(frames=pick(result.frames), lengths=pick(result.lengths),
                             scores=pick(result.scores), finished=pick(result.finished))  # fmt: skip
