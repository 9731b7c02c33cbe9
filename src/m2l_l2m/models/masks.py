"""Lengths and masks of the tokenizer's sequences: frames, and codes of ``stride`` frames."""

from __future__ import annotations

import torch


def code_lengths(frame_lengths: torch.Tensor, stride: int) -> torch.Tensor:
    """[B] frames -> [B] codes: ``ceil(frames / stride)``."""
    return torch.div(frame_lengths + stride - 1, stride, rounding_mode="floor")


def step_mask(lengths: torch.Tensor, steps: int) -> torch.Tensor:
    """[B] lengths -> [B, 1, steps] float mask, 1 at real steps."""
    return (torch.arange(steps, device=lengths.device)[None, :] < lengths[:, None]).float()[:, None, :]
