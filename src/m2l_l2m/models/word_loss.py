"""The discrete decoders' training loss: cross entropy over the real target tokens of padded rows
(the describer's words, the token model's motion codes)."""

from __future__ import annotations

import torch
from torch import nn


def masked_cross_entropy(logits: torch.Tensor, targets: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Mean cross entropy over the real target words only.

    :param logits: [B, L, V]; :param targets: [B, L] ids; :param lengths: [B] real targets per row.
    """
    mask = torch.arange(targets.shape[1], device=targets.device)[None, :] < lengths[:, None]
    losses = nn.functional.cross_entropy(logits.transpose(1, 2), targets, reduction="none")
    return (losses * mask).sum() / mask.sum().clamp(min=1)
