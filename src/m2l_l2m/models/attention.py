"""Attention of a decoder over an encoder's per-step outputs, masked to each sequence's true length.

Two scores (``kind``): ``luong``, multiplicative ("general", Luong et al. 2015: score = q . W m) and
``bahdanau``, additive (Bahdanau et al. 2015: score = v . tanh(W_q q + W_m m)). The memory's share of
the score (``keys``) depends only on the encoder's outputs, so it is computed once per input and
kept in the decoding state; every decoder step then costs one small product per row.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn

ATTENTION_KINDS = ("luong", "bahdanau")


class Attention(nn.Module):
    """Scores a query against every memory step; returns the weighted memory and the weights.

    :param query_size: Q, the decoder state's size.
    :param memory_size: M, the encoder output's size.
    :param kind: ``luong`` or ``bahdanau``.
    :param attention_size: A, the additive score's hidden size (Q for ``luong``, where it is unused).
    """

    def __init__(self, query_size: int, memory_size: int, kind: str = "luong", attention_size: int | None = None):
        super().__init__()
        if kind not in ATTENTION_KINDS:
            raise ValueError(f"attention kind must be one of {', '.join(ATTENTION_KINDS)}, got {kind!r}")
        self.kind = kind
        if kind == "luong":
            self.memory_projection = nn.Linear(memory_size, query_size, bias=False)
        else:
            size = attention_size or query_size
            self.memory_projection = nn.Linear(memory_size, size, bias=False)
            self.query_projection = nn.Linear(query_size, size, bias=True)
            self.score = nn.Linear(size, 1, bias=False)

    def keys(self, memory: torch.Tensor) -> torch.Tensor:
        """[B, T, M] memory -> [B, T, K] keys (K = Q for luong, A for bahdanau)."""
        return self.memory_projection(memory)

    def forward(
        self, query: torch.Tensor, keys: torch.Tensor, memory: torch.Tensor, mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Attend with queries [B, L, Q] (teacher forcing) or [B, Q] (one decoding step).

        :param keys: [B, T, K] from :meth:`keys`; :param memory: [B, T, M];
        :param mask: [B, T] bool, True at each sequence's real steps (at least one per row).
        :return: (context [B, L, M] or [B, M], weights [B, L, T] or [B, T]; zero at padded steps).
        """
        single = query.dim() == 2
        q = query.unsqueeze(1) if single else query  # [B, L, Q]
        if self.kind == "luong":
            scores = torch.einsum("blq,btq->blt", q, keys)
        else:
            hidden = torch.tanh(self.query_projection(q).unsqueeze(2) + keys.unsqueeze(1))  # [B, L, T, A]
            scores = self.score(hidden).squeeze(-1)
        scores = scores.masked_fill(~mask.unsqueeze(1), float("-inf"))
        weights = torch.softmax(scores, dim=-1)
        context = torch.bmm(weights, memory)
        if single:
            return context.squeeze(1), weights.squeeze(1)
        return context, weights


def length_mask(lengths: torch.Tensor, steps: int) -> torch.Tensor:
    """[B, steps] bool: True where the step index is below each row's length."""
    return torch.arange(steps, device=lengths.device)[None, :] < lengths[:, None]


class Memory(NamedTuple):
    """What the attention reads: keys [B, T, K], the encoder outputs [B, T, C] and the mask [B, T]."""

    keys: torch.Tensor
    values: torch.Tensor
    mask: torch.Tensor

    def select(self, index: torch.Tensor) -> Memory:
        return Memory(self.keys.index_select(0, index), self.values.index_select(0, index),
                      self.mask.index_select(0, index))  # fmt: skip
