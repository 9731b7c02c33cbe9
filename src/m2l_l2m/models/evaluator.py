"""The text-motion evaluator of the field's protocol (after Guo et al., CVPR 2022): a text encoder
and a motion encoder into one embedding space, trained contrastively on recorded pairs. It is a
judge: it never sees generated motion while it learns.

Plain ``torch.nn``; nothing here knows about Lightning.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.bigru import bidirectional_gru
from m2l_l2m.models.word_embedding import WordTable, check_word_vector_options, word_embedding


@dataclass(frozen=True)
class EvaluatorConfig:
    """Sizes of the evaluator (Guo et al.: word vectors 300, BiGRUs of 512 and 1024, 512-d embeddings;
    sized down for a 2-core CPU except the embedding)."""

    vocab_size: int
    motion_features: int  # F + 1: the model's columns and the active flag
    word_size: int = 128
    text_units: int = 256  # per direction
    conv_channels: int = 256  # two strided convolutions, x4 in time (Guo et al.: the same)
    motion_units: int = 256  # per direction
    embedding: int = 512
    dropout: float = 0.2
    temperature: float = 0.07  # of the contrastive loss
    word_vectors: str | None = None  # pretrained word vectors in the text encoder (glove-6b-50d); None: learned
    word_vectors_mode: str = "frozen"  # frozen | fine_tuned | hybrid
    word_vectors_dropout: float = 0.05  # hybrid: the share of training words read without their learned part
    word_vectors_limit: int = 200_000  # the vectors' most frequent words added to the input vocabulary

    def __post_init__(self) -> None:
        check_word_vector_options(self.word_vectors_mode)
        for name in ("word_size", "text_units", "conv_channels", "motion_units", "embedding"):
            if getattr(self, name) < 1:
                raise ConfigError(f"model.net.{name} must be >= 1, got {getattr(self, name)}")
        if not self.temperature > 0:
            raise ConfigError(f"model.net.temperature must be > 0, got {self.temperature}")

    def to_dict(self) -> dict:
        return asdict(self)


def _last_states(rnn: nn.GRU, inputs: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """The forward and backward final states of a 1-layer BiGRU over padded [B, T, D]: [B, 2H]."""
    _, hidden = bidirectional_gru(rnn, inputs, lengths.clamp(min=1))  # [2, B, H]
    return torch.cat([hidden[0], hidden[1]], dim=-1)


class TextEncoder(nn.Module):
    """Word embeddings, a BiGRU, a linear map of its final states to the embedding."""

    def __init__(self, cfg: EvaluatorConfig, word_table: WordTable | None = None) -> None:
        super().__init__()
        if (cfg.word_vectors is None) != (word_table is None):
            raise ValueError("model.net.word_vectors and the word table come together (one is missing)")
        if word_table is None:
            self.embed = nn.Embedding(cfg.vocab_size, cfg.word_size, padding_idx=0)
        else:
            self.embed = word_embedding(
                cfg.vocab_size, cfg.word_size, word_table, cfg.word_vectors_mode, cfg.word_vectors_dropout
            )
        self.rnn = nn.GRU(cfg.word_size, cfg.text_units, batch_first=True, bidirectional=True)
        self.out = nn.Sequential(nn.Dropout(cfg.dropout), nn.Linear(2 * cfg.text_units, cfg.embedding))

    def forward(self, words: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Word ids [B, L] (SOS ... EOS, PAD 0) with [B] lengths -> embeddings [B, E]."""
        return self.out(_last_states(self.rnn, self.embed(words), lengths))


class MotionEncoder(nn.Module):
    """Two strided 1-D convolutions (x4 in time), a BiGRU, a linear map of its final states.

    Each convolution's outputs past a motion's own length are zeroed, so that a motion's embedding
    does not depend on how much padding its batch has."""

    def __init__(self, cfg: EvaluatorConfig) -> None:
        super().__init__()
        c = cfg.conv_channels
        self.convs = nn.ModuleList([nn.Conv1d(cfg.motion_features, c, 4, stride=2, padding=1),
                                    nn.Conv1d(c, c, 4, stride=2, padding=1)])  # fmt: skip
        self.act = nn.Sequential(nn.Dropout(cfg.dropout), nn.LeakyReLU(0.2))
        self.rnn = nn.GRU(c, cfg.motion_units, batch_first=True, bidirectional=True)
        self.out = nn.Sequential(nn.Dropout(cfg.dropout), nn.Linear(2 * cfg.motion_units, cfg.embedding))

    def forward(self, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Motions [B, T, F+1] (z-scored, the active flag last) with [B] lengths -> embeddings [B, E]."""
        if motion.shape[1] < 4:  # the convolutions need four frames
            motion = F.pad(motion, (0, 0, 0, 4 - motion.shape[1]))
        steps, valid = motion.transpose(1, 2), lengths.to(motion.device).clamp(min=4)
        for conv in self.convs:
            steps = self.act(conv(steps))  # [B, C, floor(T / 2)]
            valid = torch.div(valid, 2, rounding_mode="floor")
            keep = torch.arange(steps.shape[-1], device=steps.device)[None, :] < valid[:, None]
            steps = steps * keep[:, None, :]
        return self.out(_last_states(self.rnn, steps.transpose(1, 2), valid.clamp(1, steps.shape[-1])))


class TextMotionEvaluator(nn.Module):
    """Both encoders. :meth:`loss` is the symmetric InfoNCE over a batch's cosine similarities.

    :param word_table: with ``cfg.word_vectors``, the text encoder's pretrained vectors.
    """

    def __init__(self, cfg: EvaluatorConfig, word_table: WordTable | None = None) -> None:
        super().__init__()
        self.cfg = cfg
        self.text = TextEncoder(cfg, word_table)
        self.motion = MotionEncoder(cfg)

    def loss(self, text: torch.Tensor, motion: torch.Tensor, same_motion: torch.Tensor | None = None) -> torch.Tensor:
        """Symmetric InfoNCE of embeddings [B, E] paired by row.

        :param same_motion: [B, B] bool, True where two rows share a motion (several annotations of
            one motion in a batch): those are not counted as negatives.
        """
        t, m = F.normalize(text, dim=-1), F.normalize(motion, dim=-1)
        logits = t @ m.T / self.cfg.temperature
        if same_motion is not None:
            eye = torch.eye(len(t), dtype=torch.bool, device=t.device)
            logits = logits.masked_fill(same_motion & ~eye, float("-inf"))
        target = torch.arange(len(t), device=t.device)
        return 0.5 * (F.cross_entropy(logits, target) + F.cross_entropy(logits.T, target))


def normalized(embeddings: torch.Tensor) -> torch.Tensor:
    """The protocol's embedding: unit length (the evaluator is trained on cosine similarities)."""
    return F.normalize(embeddings, dim=-1)
