"""The contract of the searches, and what they share.

A discrete search takes a decoder only through two functions, so it serves any of them (words for
motion to language, motion tokens for the token model):

- ``step(tokens [N], state) -> (log_probs [N, V], state)``
- ``reorder(state, index [N']) -> state`` (select rows of a state)

and returns a :class:`BeamResult`, W hypotheses per input, best first. The strategies, one file
each: :func:`~m2l_l2m.decoding.beam_search.beam_search` (the paper's beam, every row at every
step), :func:`~m2l_l2m.decoding.lean_beam_search.lean_beam_search` (the same result with less
work; what the models use) and :func:`~m2l_l2m.decoding.token_sampling.sample_search` (top-k /
nucleus samples). Over continuous frames the mixture-density model has its own,
:func:`~m2l_l2m.decoding.sampling_beam_search.sampling_beam_search`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, TypeVar

import torch

S = TypeVar("S")
StepFn = Callable[[torch.Tensor, S], tuple[torch.Tensor, S]]
ReorderFn = Callable[[S, torch.Tensor], S]


@dataclass
class BeamResult:
    """W hypotheses per input, best first.

    :ivar tokens: [B, W, L] int64 generated tokens (EOS included when emitted), then padding.
    :ivar lengths: [B, W] tokens per hypothesis, EOS included.
    :ivar scores: [B, W] total log-probabilities.
    :ivar finished: [B, W] True where the hypothesis ended in EOS (False: stopped at the maximum length).
    """

    tokens: torch.Tensor
    lengths: torch.Tensor
    scores: torch.Tensor
    finished: torch.Tensor


class DiscreteSearch(Protocol):
    """What :func:`~m2l_l2m.decoding.describe.beam_describe` and the token model accept as a search."""

    def __call__(
        self,
        step: StepFn,
        reorder: ReorderFn,
        state: S,
        batch_size: int,
        width: int,
        max_length: int,
        sos_id: int,
        eos_id: int,
        pad_id: int = 0,
        length_penalty: float = 0.0,
        min_length: int | torch.Tensor = 0,
        stop_at: torch.Tensor | None = None,
    ) -> BeamResult: ...


def length_normalised(scores: torch.Tensor, lengths: torch.Tensor, alpha: float) -> torch.Tensor:
    """GNMT length penalty: score / ((5 + length) / 6) ** alpha; alpha = 0 leaves scores as they are."""
    if alpha == 0.0:
        return scores
    return scores / ((5.0 + lengths.to(scores.dtype)) / 6.0) ** alpha


def limit_lengths(
    log_probs: torch.Tensor,
    t: int,
    inputs: torch.Tensor,
    eos_id: int,
    min_length: int | torch.Tensor = 0,
    stop_at: torch.Tensor | None = None,
) -> None:
    """In place, at step ``t``: EOS refused in the rows [N, V] of inputs ``inputs`` [N] that have not
    had ``min_length`` tokens (an int, or [B] per input), and the only choice in those that reached
    ``stop_at`` [B] (its own log-probability kept)."""
    if isinstance(min_length, torch.Tensor):
        log_probs[t < min_length[inputs], eos_id] = float("-inf")
    elif t < min_length:
        log_probs[:, eos_id] = float("-inf")
    if stop_at is not None:
        force = t >= stop_at[inputs]
        if bool(force.any()):
            eos = log_probs[force, eos_id]
            log_probs[force] = float("-inf")
            log_probs[force, eos_id] = torch.nan_to_num(eos, neginf=-1e4)  # finite even where EOS was refused


def needs_limits(t: int, min_length: int | torch.Tensor, stop_at: torch.Tensor | None) -> bool:
    """Whether :func:`limit_lengths` has anything to do at step ``t``."""
    return stop_at is not None or isinstance(min_length, torch.Tensor) or t < min_length


def sort_hypotheses(result: BeamResult, length_penalty: float) -> BeamResult:
    """Order each input's hypotheses by (length-normalised) score, best first."""
    ranking = length_normalised(result.scores, result.lengths, length_penalty)
    order = ranking.argsort(dim=1, descending=True, stable=True)
    take = lambda t: t.gather(1, order) if t.dim() == 2 else t.gather(1, order[..., None].expand_as(t))  # noqa: E731
    return BeamResult(take(result.tokens), take(result.lengths), take(result.scores), take(result.finished))


def check_sizes(width: int, max_length: int) -> None:
    """:raises ValueError: unless both are positive."""
    if width < 1 or max_length < 1:
        raise ValueError(f"width and max_length must be positive, got {width} and {max_length}")


def device_of(state: object) -> torch.device:
    """The device of a decoding state (a tensor, or the first tensor of a tuple or list; else the CPU)."""
    if isinstance(state, torch.Tensor):
        return state.device
    if isinstance(state, (tuple, list)):
        for item in state:
            if isinstance(item, torch.Tensor):
                return item.device
    return torch.device("cpu")


@dataclass
class BeamStep:
    """The beams after a step: ``scores`` [B, W] of the survivors, their ``parent`` rows (None
    before the first step) and last ``tokens`` [B*W], their ``lengths`` [B*W] and whether they are
    ``finished`` [B*W]."""

    scores: torch.Tensor
    parent: torch.Tensor | None
    tokens: torch.Tensor
    lengths: torch.Tensor
    finished: torch.Tensor


def start_scores(batch_size: int, width: int, device: torch.device) -> torch.Tensor:
    """[B, W] scores before the first step: all beams start equal, so only the first is expanded."""
    scores = torch.full((batch_size, width), float("-inf"), device=device)
    scores[:, 0] = 0.0
    return scores


def start_beams(batch_size: int, width: int, sos_id: int, device: torch.device) -> BeamStep:
    """The beams before the first step: every row at SOS (scores: :func:`start_scores`)."""
    rows = batch_size * width
    return BeamStep(
        scores=start_scores(batch_size, width, device),
        parent=None,
        tokens=torch.full((rows,), sos_id, dtype=torch.long, device=device),
        lengths=torch.zeros(rows, dtype=torch.long, device=device),
        finished=torch.zeros(rows, dtype=torch.bool, device=device),
    )


def candidate_log_probs(
    log_probs: torch.Tensor,
    t: int,
    inputs: torch.Tensor,
    width: int,
    ids: tuple[int, int, int],
    min_length: int | torch.Tensor,
    stop_at: torch.Tensor | None,
) -> torch.Tensor:
    """A step's log-probabilities [N, V] as the beam's candidates, in place: PAD and SOS never
    chosen, EOS limited by :func:`limit_lengths` (``inputs`` [N]: each row's input).

    :param ids: (SOS, EOS, PAD).
    :raises ValueError: when the beam is wider than the vocabulary.
    """
    sos_id, eos_id, pad_id = ids
    if log_probs.shape[-1] < width:
        raise ValueError(f"beam width {width} exceeds the vocabulary ({log_probs.shape[-1]} tokens)")
    log_probs[:, sorted({pad_id, sos_id})] = float("-inf")
    if needs_limits(t, min_length, stop_at):
        limit_lengths(log_probs, t, inputs, eos_id, min_length, stop_at)
    return log_probs


def choose(beams: BeamStep, row_lp: torch.Tensor, row_tokens: torch.Tensor, pad_id: int, eos_id: int) -> BeamStep:
    """The W best of each input's W*W candidates (each row cut to its own top W, [B*W, W]: only a
    row's own top W can survive, the same result as W*V with less work). A finished row offers one
    candidate, PAD at no cost, and stays finished."""
    b, w = beams.scores.shape
    finished = beams.finished
    frozen = torch.full((w,), float("-inf"), device=row_lp.device)
    frozen[0] = 0.0
    if bool(finished.any()):
        row_lp = torch.where(finished[:, None], frozen, row_lp)
        row_tokens = row_tokens.masked_fill(finished[:, None], pad_id)
    candidates = (beams.scores.reshape(-1, 1) + row_lp).reshape(b, w * w)
    scores, flat = candidates.topk(w, dim=1)
    offsets = (torch.arange(b, device=scores.device) * w)[:, None]
    parent = (offsets + torch.div(flat, w, rounding_mode="floor")).reshape(-1)
    tokens = row_tokens.reshape(b, w * w).gather(1, flat).reshape(-1)
    parent_finished = finished[parent]
    return BeamStep(
        scores=scores,
        parent=parent,
        tokens=tokens,
        lengths=beams.lengths[parent] + (~parent_finished).long(),
        finished=parent_finished | (tokens == eos_id),
    )


def backtrack(parents: list[torch.Tensor], choices: list[torch.Tensor]) -> torch.Tensor:
    """[N, steps] token histories of the final rows, from per-step parent pointers and tokens."""
    row = torch.arange(choices[-1].shape[0], device=choices[-1].device)
    columns = []
    for parent, token in zip(reversed(parents), reversed(choices)):
        columns.append(token[row])
        row = parent[row]
    return torch.stack(columns[::-1], dim=1)


def beam_result(
    parents: list[torch.Tensor], choices: list[torch.Tensor], last: BeamStep, length_penalty: float
) -> BeamResult:
    """The search's result from its per-step choices and its last step, sorted."""
    b, w = last.scores.shape
    result = BeamResult(
        tokens=backtrack(parents, choices).reshape(b, w, -1),
        lengths=last.lengths.reshape(b, w),
        scores=last.scores,
        finished=last.finished.reshape(b, w),
    )
    return sort_hypotheses(result, length_penalty)
