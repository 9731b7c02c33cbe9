"""The motion tokenizer's convolutional stacks (after T2M-GPT): frames -> encoder outputs at a code
per ``stride`` frames, and code vectors -> frames. Every layer's output is multiplied by the mask of
real steps at its own resolution, which is what the convolutions' zero padding sees at a sequence's
end, so a motion gets the same outputs alone and in a padded batch."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn
from torch.nn import functional as F

from m2l_l2m.models.masks import code_lengths, step_mask

if TYPE_CHECKING:
    from m2l_l2m.models.tokenizer import TokenizerConfig


class ResidualBlock(nn.Module):
    """x + conv1x1(relu(conv3(relu(x)))) with a dilated 3-wide convolution; masked after."""

    def __init__(self, width: int, dilation: int) -> None:
        super().__init__()
        self.conv = nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation)
        self.project = nn.Conv1d(width, width, 1)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """[B, C, T] with mask [B, 1, T] -> [B, C, T]."""
        h = self.conv(F.relu(x)) * mask
        return (x + self.project(F.relu(h))) * mask


class MotionEncoder1D(nn.Module):
    """Frames [B, T, F] -> encoder outputs [B, N, D], N = ceil(T / stride)."""

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.inp = nn.Conv1d(cfg.motion_features, cfg.width, 3, padding=1)
        self.down = nn.ModuleList(nn.Conv1d(cfg.width, cfg.width, 4, stride=2, padding=1) for _ in range(cfg.levels))
        self.blocks = nn.ModuleList(
            nn.ModuleList(ResidualBlock(cfg.width, 3**d) for d in range(cfg.depth)) for _ in range(cfg.levels)
        )
        self.out = nn.Conv1d(cfg.width, cfg.code_size, 3, padding=1)

    def forward(self, frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        x = frames.transpose(1, 2)
        mask = step_mask(lengths, x.shape[-1])
        x = F.relu(self.inp(x * mask)) * mask
        for down, blocks in zip(self.down, self.blocks):
            if x.shape[-1] % 2:  # an odd length: one zero step, as a shorter motion's padding
                x = F.pad(x, (0, 1))
            lengths = code_lengths(lengths, 2)
            mask = step_mask(lengths, x.shape[-1] // 2)
            x = down(x) * mask
            for block in blocks:
                x = block(x, mask)
        return (self.out(x) * mask).transpose(1, 2)


class MotionDecoder1D(nn.Module):
    """Code vectors [B, N, D] -> frames [B, N * stride, F]."""

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.inp = nn.Conv1d(cfg.code_size, cfg.width, 3, padding=1)
        self.blocks = nn.ModuleList(
            nn.ModuleList(ResidualBlock(cfg.width, 3**d) for d in reversed(range(cfg.depth))) for _ in range(cfg.levels)
        )
        self.up = nn.ModuleList(nn.Conv1d(cfg.width, cfg.width, 3, padding=1) for _ in range(cfg.levels))
        outputs = cfg.motion_features + int(cfg.root_gate)
        self.out = nn.Sequential(nn.ReLU(), nn.Conv1d(cfg.width, outputs, 3, padding=1))

    def forward(self, vectors: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param lengths: [B] codes per row; the frames after ``lengths * stride`` are zeros.

        :return: [B, N * stride, F], with the decoder's root gate [B, N * stride, F + 1] (the last
            channel a per-frame logit of the root's moving).
        """
        x = vectors.transpose(1, 2)
        mask = step_mask(lengths, x.shape[-1])
        x = F.relu(self.inp(x * mask)) * mask
        for blocks, up in zip(self.blocks, self.up):
            for block in blocks:
                x = block(x, mask)
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            lengths = lengths * 2
            mask = step_mask(lengths, x.shape[-1])
            x = up(x) * mask
        return (self.out(x) * mask).transpose(1, 2)
