"""The search state of the discrete decoders (words, or motion tokens) and its row selection."""

from __future__ import annotations

from typing import NamedTuple

import torch

from m2l_l2m.models.attention import Memory


class DecodingState(NamedTuple):
    """The search state of the discrete decoder (:class:`WordDecoder`: words, or motion tokens).

    :ivar hidden: [layers, N, units]; :ivar context_proj: [layers, N, 3*units], the context's share of
    each layer's input projection; :ivar token_proj: per layer [V, 3*units], shared by all rows;
    :ivar memory: the attention's memory, rows [N, ...], or None without attention;
    :ivar elapsed: [N] tokens emitted and :ivar total: [N] the sequence's length, for the progress
    input (else None); :ivar counts: [N] the sentences' named counts (0: none), for the count input;
    :ivar span: [N, 2] the steps where the action starts and ends, for the span input;
    :ivar fed: [N, C] the step before's attended outputs, with input feeding (else None);
    :ivar coverage: [N, T] the attention weights of the tokens so far, summed, with coverage (else None).
    """

    hidden: torch.Tensor
    context_proj: torch.Tensor
    token_proj: list[torch.Tensor]
    memory: Memory | None = None
    elapsed: torch.Tensor | None = None
    total: torch.Tensor | None = None
    counts: torch.Tensor | None = None
    span: torch.Tensor | None = None
    fed: torch.Tensor | None = None
    coverage: torch.Tensor | None = None


def reorder_state(state: DecodingState, index: torch.Tensor) -> DecodingState:
    """Select rows ``index`` [N'] of a decoding state (hidden and context rows are dimension 1, the
    attention memory's dimension 0; word projections are shared)."""
    memory = state.memory.select(index) if state.memory is not None else None
    pick = lambda t: None if t is None else t.index_select(0, index)  # noqa: E731
    return DecodingState(state.hidden.index_select(1, index), state.context_proj.index_select(1, index),
                         state.token_proj, memory, pick(state.elapsed), pick(state.total),
                         pick(state.counts), pick(state.span), pick(state.fed), pick(state.coverage))  # fmt: skip
