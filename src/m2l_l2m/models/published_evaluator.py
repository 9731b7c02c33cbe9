"""The text-motion evaluator of Guo et al. (CVPR 2022), whose published KIT-ML and HumanML3D weights
every text-to-motion paper reports its table with: written here so that those weights load into it
(the parameter names are theirs), never unpickled.

Motion side: two strided convolutions (x4 in time) over the features without the 4 foot contacts,
then a BiGRU from a learnt initial state over the valid steps; text side: GloVe word vectors plus a
projected part-of-speech one-hot, then a BiGRU. Both end in Linear, LayerNorm, LeakyReLU, Linear to
a 512-d embedding that is not normalised (the protocol measures Euclidean distances between them).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence

UNIT_LENGTH = 4
"""Frames per step of the motion GRU (the convolutions' stride, 2 x 2)."""


@dataclass(frozen=True)
class PublishedEvaluatorConfig:
    """Sizes of Guo et al.'s ``EvaluatorModelWrapper`` (their ``dim_*`` options).

    :ivar motion_features: D of the dataset (251 for KIT-ML, 263 for HumanML3D); the encoder reads D - 4.
    """

    motion_features: int = 251
    word_size: int = 300
    pos_size: int = 15
    text_hidden: int = 512
    movement_hidden: int = 512
    movement_latent: int = 512
    motion_hidden: int = 1024
    embedding: int = 512


def _head(hidden: int, out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(hidden * 2, hidden), nn.LayerNorm(hidden), nn.LeakyReLU(0.2), nn.Linear(hidden, out))


class MovementEncoder(nn.Module):
    """[B, T, D - 4] -> [B, T // 4, latent] (their ``MovementConvEncoder``)."""

    def __init__(self, features: int, hidden: int, latent: int) -> None:
        super().__init__()
        self.main = nn.Sequential(
            nn.Conv1d(features, hidden, 4, 2, 1), nn.Dropout(0.2), nn.LeakyReLU(0.2),
            nn.Conv1d(hidden, latent, 4, 2, 1), nn.Dropout(0.2), nn.LeakyReLU(0.2),
        )  # fmt: skip
        self.out_net = nn.Linear(latent, latent)

    def forward(self, motion: torch.Tensor) -> torch.Tensor:
        return self.out_net(self.main(motion.transpose(1, 2)).transpose(1, 2))


class SequenceEncoder(nn.Module):
    """A BiGRU from a learnt initial state over the valid steps, its two last states through the
    head: [B, L, input] and [B] lengths -> [B, out] (their ``*EncoderBiGRUCo``)."""

    def __init__(self, inputs: int, hidden: int, out: int) -> None:
        super().__init__()
        self.input_emb = nn.Linear(inputs, hidden)
        self.gru = nn.GRU(hidden, hidden, batch_first=True, bidirectional=True)
        self.output_net = _head(hidden, out)
        self.hidden = nn.Parameter(torch.zeros(2, 1, hidden))

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        packed = pack_padded_sequence(self.input_emb(x), lengths.cpu(), batch_first=True, enforce_sorted=False)
        _, last = self.gru(packed, self.hidden.expand(-1, x.shape[0], -1).contiguous())
        return self.output_net(torch.cat([last[0], last[1]], dim=-1))


class TextEncoder(SequenceEncoder):
    """Word vectors [B, L, 300] plus the projected POS one-hots [B, L, 15] -> [B, out]."""

    def __init__(self, word_size: int, pos_size: int, hidden: int, out: int) -> None:
        super().__init__(word_size, hidden, out)
        self.pos_emb = nn.Linear(pos_size, word_size)

    def forward(self, words: torch.Tensor, pos: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        return super().forward(words + self.pos_emb(pos), lengths)


class PublishedEvaluator(nn.Module):
    """The three encoders under the names of their checkpoint's entries."""

    def __init__(self, config: PublishedEvaluatorConfig) -> None:
        super().__init__()
        self.config = config
        self.movement_encoder = MovementEncoder(config.motion_features - 4, config.movement_hidden,
                                                config.movement_latent)  # fmt: skip
        self.motion_encoder = SequenceEncoder(config.movement_latent, config.motion_hidden, config.embedding)
        self.text_encoder = TextEncoder(config.word_size, config.pos_size, config.text_hidden, config.embedding)

    def embed_motions(self, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, T, D] features z-scored by the evaluator's statistics (contacts included, dropped here)
        and [B] lengths -> [B, E]. As in their data loader, a motion is cut to a multiple of 4 frames
        (at least 4) and zeros follow it; it counts ``length // 4`` steps."""
        steps = (lengths.to(motion.device) // UNIT_LENGTH).clamp(min=1)
        valid = torch.arange(motion.shape[1], device=motion.device)[None, :] < (steps * UNIT_LENGTH)[:, None]
        movements = self.movement_encoder(motion[..., :-4] * valid[..., None])
        steps = steps.clamp(max=movements.shape[1])
        return self.motion_encoder(movements, steps)

    def embed_texts(self, words: torch.Tensor, pos: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """[B, L, 300] word vectors, [B, L, 15] POS one-hots, [B] lengths -> [B, E]."""
        return self.text_encoder(words, pos, lengths)
