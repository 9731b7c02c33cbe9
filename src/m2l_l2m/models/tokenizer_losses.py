"""The motion tokenizer's losses: smooth L1 of the frames and of their frame differences, and the
root gate's cross entropy against whether the recorded root moves."""

from __future__ import annotations

import torch
from torch.nn import functional as F

from m2l_l2m.models.masks import step_mask
from m2l_l2m.models.tokenizer import root_moves


def reconstruction_loss(
    rebuilt: torch.Tensor, frames: torch.Tensor, lengths: torch.Tensor, velocity_weight: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """(smooth-L1 of the frames, smooth-L1 of their frame differences), each a mean over real values.
    Torch's beta of 1.0 makes it a squared error for nearly every reconstruction error of a z-scored
    motion.

    :param rebuilt: [B, T, F]; :param frames: [B, T, F]; :param lengths: [B].
    """
    mask = step_mask(lengths, frames.shape[1]).transpose(1, 2)  # [B, T, 1]
    per_value = F.smooth_l1_loss(rebuilt, frames, reduction="none") * mask
    frame_loss = per_value.sum() / (mask.sum() * frames.shape[-1]).clamp(min=1)
    if velocity_weight == 0 or frames.shape[1] < 2:
        return frame_loss, frame_loss.new_zeros(())
    pair = mask[:, 1:] * mask[:, :-1]
    diff = F.smooth_l1_loss(rebuilt.diff(dim=1), frames.diff(dim=1), reduction="none") * pair
    return frame_loss, diff.sum() / (pair.sum() * frames.shape[-1]).clamp(min=1)


def root_gate_loss(
    root_moving: torch.Tensor, frames: torch.Tensor, lengths: torch.Tensor, columns: int
) -> torch.Tensor:
    """Binary cross entropy of [B] root-moving logits against :func:`root_moves` of the frames."""
    target = root_moves(frames, lengths, columns).to(root_moving.dtype)
    return F.binary_cross_entropy_with_logits(root_moving, target)
