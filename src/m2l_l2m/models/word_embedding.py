"""A sentence encoder's word embedding read from pretrained word vectors (the paper's section 4.2
plan: "use the weights of an embedding layer that was pre-trained on a large text corpus").

Ids below ``trained`` are the corpus's training words, the ids above words that only the vectors
know. A word is embedded as ``projection(vector)`` [E] from its D-dimensional vector:

- ``frozen``: every word that has a pretrained vector keeps it; a training word without one (the
  special tokens, a misspelling the normaliser does not fix) learns its own;
- ``fine_tuned``: the training words' vectors start from the pretrained ones and are trained; the
  other words keep theirs (no sentence of training holds them);
- ``hybrid``: ``frozen``'s embedding plus a learned embedding of each training word, which training
  drops for a share ``word_dropout`` of the words (inverted dropout) so that the model also learns to
  read a word by its vector alone, as it reads a word the corpus never wrote (no learned part).

The learned projection is shared by all words, so a word the corpus never wrote lands where its
vector's neighbours among the training words land. The pretrained table is not saved in the
checkpoint (it is rebuilt from the installed package); the trained rows and the projection are.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn

from m2l_l2m.errors import ConfigError

WORD_VECTOR_MODES = ("frozen", "fine_tuned", "hybrid")


def check_word_vector_options(mode: str) -> None:
    """:raises ConfigError: for a mode that is not one of :data:`WORD_VECTOR_MODES`."""
    if mode not in WORD_VECTOR_MODES:
        raise ConfigError(f"model.net.word_vectors_mode must be one of {', '.join(WORD_VECTOR_MODES)}, got {mode!r}")


class WordTable(NamedTuple):
    """Pretrained ``vectors`` [V, D] of every input id (zeros where none), ``has_vector`` [V] bool,
    and ``trained``: how many of the first ids are training words."""

    vectors: torch.Tensor
    has_vector: torch.Tensor
    trained: int


class PretrainedWordEmbedding(nn.Module):
    """Word ids [...] -> embeddings [..., size] through pretrained vectors and a learned projection."""

    def __init__(self, table: WordTable, size: int, mode: str = "frozen", word_dropout: float = 0.05) -> None:
        super().__init__()
        check_word_vector_options(mode)
        if not 0 < table.trained <= table.vectors.shape[0]:
            raise ValueError(f"trained words must be in 1..{table.vectors.shape[0]}, got {table.trained}")
        self.mode, self.trained = mode, table.trained
        vectors = table.vectors.float()
        self.register_buffer("vectors", vectors, persistent=False)
        self.register_buffer("has_vector", table.has_vector.bool(), persistent=False)
        own = torch.randn(table.trained, vectors.shape[1]) * vectors[table.has_vector].std().clamp(min=1e-3)
        own[table.has_vector[: table.trained]] = vectors[: table.trained][table.has_vector[: table.trained]]
        self.own = nn.Parameter(own)  # the training words' rows: learned where no vector (or all, fine_tuned)
        self.projection = nn.Linear(vectors.shape[1], size)
        if not 0.0 <= word_dropout < 1.0:
            raise ConfigError(f"model.net.word_vectors_dropout must be in [0, 1), got {word_dropout}")
        self.word_dropout = word_dropout
        self.learned = nn.Embedding(table.trained, size) if mode == "hybrid" else None

    @property
    def vocab_size(self) -> int:
        return int(self.vectors.shape[0])

    def forward(self, ids: torch.Tensor) -> torch.Tensor:
        """[...] word ids -> [..., size]."""
        pretrained = self.vectors[ids]
        trained_row = ids < self.trained
        own = self.own[ids.clamp(max=self.trained - 1)]
        use_own = trained_row if self.mode == "fine_tuned" else trained_row & ~self.has_vector[ids]
        embedded = self.projection(torch.where(use_own.unsqueeze(-1), own, pretrained))
        if self.learned is None:
            return embedded
        keep = trained_row.to(embedded.dtype)
        if self.training and self.word_dropout > 0:
            keep = keep * (torch.rand_like(keep) >= self.word_dropout) / (1 - self.word_dropout)
        return embedded + self.learned(ids.clamp(max=self.trained - 1)) * keep.unsqueeze(-1)


def word_embedding(vocab_size: int, size: int, table: WordTable | None, mode: str = "frozen",
                   word_dropout: float = 0.05) -> nn.Module:  # fmt: skip
    """Today's learned ``nn.Embedding`` without a table, else :class:`PretrainedWordEmbedding`.

    :raises ValueError: where the table's rows are not the vocabulary's size.
    """
    if table is None:
        return nn.Embedding(vocab_size, size)
    if table.vectors.shape[0] != vocab_size:
        raise ValueError(f"the word table has {table.vectors.shape[0]} rows for a vocabulary of {vocab_size}")
    return PretrainedWordEmbedding(table, size, mode, word_dropout)


def embedding_table(embedding: nn.Module, vocab_size: int) -> torch.Tensor:
    """[V, E] the embedding of every id 0..V-1 of either kind of :func:`word_embedding` (a search's
    table, as in eval mode: a learned embedding's weight, or the pretrained one of every id)."""
    if isinstance(embedding, nn.Embedding):
        return embedding.weight
    ids = torch.arange(vocab_size, device=embedding.projection.weight.device)
    training = embedding.training
    embedding.eval()  # no word dropout in a search
    try:
        return embedding(ids)
    finally:
        embedding.train(training)
