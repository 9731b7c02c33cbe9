"""Classifier-free guidance for a discrete decoder's searches (Ho and Salimans 2022; T2M-GPT and
MoMask guide their token decoders so): each step runs the decoder on the sentences and on a null
context, and the search reads

    log softmax((1 + s) * log p(token | sentence) - s * log p(token | no sentence))

which sharpens what the sentence adds over what any motion would do (s = 0: the plain decoder).
The searches stay as they are: they see N rows, and the wrappers keep the N unconditional rows as
a second half of the same state.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from m2l_l2m.models.m2l import DecodingState

Step = Callable[[torch.Tensor, DecodingState], tuple[torch.Tensor, DecodingState]]
Reorder = Callable[[DecodingState, torch.Tensor], DecodingState]


def stack_states(conditional: DecodingState, unconditional: DecodingState) -> DecodingState:
    """One state of 2N rows: the N conditional rows, then the N unconditional ones (word
    projections shared; no attention memory)."""
    if conditional.memory is not None or unconditional.memory is not None:
        raise ValueError("guidance does not stack attention memories")
    cat = lambda a, b, dim=0: None if a is None else torch.cat([a, b], dim=dim)  # noqa: E731
    return DecodingState(
        torch.cat([conditional.hidden, unconditional.hidden], dim=1),
        torch.cat([conditional.context_proj, unconditional.context_proj], dim=1),
        conditional.token_proj,
        None,
        cat(conditional.elapsed, unconditional.elapsed),
        cat(conditional.total, unconditional.total),
        cat(conditional.counts, unconditional.counts),
        cat(conditional.span, unconditional.span),
    )


def guided(step: Step, reorder: Reorder, scale: float) -> tuple[Step, Reorder]:
    """A search's ``step`` and ``reorder`` over states of :func:`stack_states`: the step gives the
    guided log probabilities [N, V] of the N conditional rows; reordering picks the same rows of
    both halves."""

    def guided_step(tokens: torch.Tensor, state: DecodingState) -> tuple[torch.Tensor, DecodingState]:
        n = tokens.shape[0]
        log_p, new_state = step(torch.cat([tokens, tokens]), state)
        mixed = (1.0 + scale) * log_p[:n] - scale * log_p[n:]
        return torch.log_softmax(mixed, dim=-1), new_state

    def guided_reorder(state: DecodingState, index: torch.Tensor) -> DecodingState:
        half = state.hidden.shape[1] // 2
        return reorder(state, torch.cat([index, index + half]))

    return guided_step, guided_reorder
