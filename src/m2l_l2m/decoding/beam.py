"""Beam search over discrete tokens, batched, and a plain per-example version of the same search.

The search is the paper's (section 4.2): W hypotheses per input; at each step every live
hypothesis is expanded over the vocabulary and the W best of the W*V candidates survive; a
hypothesis that emits EOS is finished and kept aside unchanged (it competes with its final score
and is never expanded again); the search ends when all W are finished or at the maximum length.
A hypothesis's score is the sum of its step log-probabilities, EOS included.

Both implementations take a model only through two functions, so they serve any decoder:

- ``step(tokens [N], state) -> (log_probs [N, V], state)``
- ``reorder(state, index [N']) -> state`` (select rows of a state)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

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


def length_normalised(scores: torch.Tensor, lengths: torch.Tensor, alpha: float) -> torch.Tensor:
    """GNMT length penalty: score / ((5 + length) / 6) ** alpha; alpha = 0 leaves scores as they are."""
    if alpha == 0.0:
        return scores
    return scores / ((5.0 + lengths.to(scores.dtype)) / 6.0) ** alpha


def _expand(log_probs: torch.Tensor, finished: torch.Tensor, pad_id: int, banned: tuple[int, ...]) -> torch.Tensor:
    """Step log-probabilities [N, V] as candidates: a finished row offers only ``pad_id`` at 0."""
    lp = log_probs.clone()
    if banned:
        lp[:, list(banned)] = float("-inf")
    lp[finished] = float("-inf")
    lp[finished, pad_id] = 0.0
    return lp


def _sort(result: BeamResult, length_penalty: float) -> BeamResult:
    """Order each input's hypotheses by (length-normalised) score, best first."""
    ranking = length_normalised(result.scores, result.lengths, length_penalty)
    order = ranking.argsort(dim=1, descending=True, stable=True)
    take = lambda t: t.gather(1, order) if t.dim() == 2 else t.gather(1, order[..., None].expand_as(t))  # noqa: E731
    return BeamResult(take(result.tokens), take(result.lengths), take(result.scores), take(result.finished))


def beam_search(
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
) -> BeamResult:
    """Batched beam search: all B inputs and W beams advance together as B*W rows.

    :param state: the decoding state of the B inputs (rows in input order); it is expanded to
        B*W rows here and reordered by index after each step.
    :param length_penalty: alpha of :func:`length_normalised` for the final ranking (0: off, as the paper).
    """
    if width < 1 or max_length < 1:
        raise ValueError(f"width and max_length must be positive, got {width} and {max_length}")
    device = _device_of(state)
    b, w = batch_size, width
    rows = torch.arange(b, device=device).repeat_interleave(w)
    state = reorder(state, rows)
    scores = torch.full((b, w), float("-inf"), device=device)
    scores[:, 0] = 0.0  # all beams start equal: expand only the first at step one
    last = torch.full((b * w,), sos_id, dtype=torch.long, device=device)
    finished = torch.zeros(b * w, dtype=torch.bool, device=device)
    lengths = torch.zeros(b * w, dtype=torch.long, device=device)
    offsets = (torch.arange(b, device=device) * w)[:, None]
    banned = tuple(sorted({pad_id, sos_id}))
    parents, choices = [], []  # per step: [B*W] parent rows and chosen tokens, backtracked at the end
    # A finished row offers one candidate, PAD at no cost. Only a row's own top W can survive, so
    # each row is cut to its top W before the per-input top W of W*W (same result as W*V, less work).
    frozen = torch.full((w,), float("-inf"), device=device)
    frozen[0] = 0.0
    for _ in range(max_length):
        log_probs, state = step(last, state)
        if log_probs.shape[-1] < w:
            raise ValueError(f"beam width {w} exceeds the vocabulary ({log_probs.shape[-1]} tokens)")
        log_probs[:, list(banned)] = float("-inf")
        row_lp, row_tokens = log_probs.topk(w, dim=1)
        if bool(finished.any()):
            row_lp = torch.where(finished[:, None], frozen, row_lp)
            row_tokens = row_tokens.masked_fill(finished[:, None], pad_id)
        candidates = (scores.reshape(-1, 1) + row_lp).reshape(b, w * w)
        scores, flat = candidates.topk(w, dim=1)
        parent = (offsets + torch.div(flat, w, rounding_mode="floor")).reshape(-1)
        last = row_tokens.reshape(b, w * w).gather(1, flat).reshape(-1)
        state = reorder(state, parent)
        parent_finished = finished[parent]
        parents.append(parent)
        choices.append(last)
        lengths = lengths[parent] + (~parent_finished).long()
        finished = parent_finished | (last == eos_id)
        if bool(finished.all()):
            break
    tokens = _backtrack(parents, choices)
    result = BeamResult(
        tokens=tokens.reshape(b, w, -1),
        lengths=lengths.reshape(b, w),
        scores=scores,
        finished=finished.reshape(b, w),
    )
    return _sort(result, length_penalty)


def _backtrack(parents: list[torch.Tensor], choices: list[torch.Tensor]) -> torch.Tensor:
    """[N, steps] token histories of the final rows, from per-step parent pointers and tokens."""
    row = torch.arange(choices[-1].shape[0], device=choices[-1].device)
    columns = []
    for parent, token in zip(reversed(parents), reversed(choices)):
        columns.append(token[row])
        row = parent[row]
    return torch.stack(columns[::-1], dim=1)


def beam_search_reference(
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
) -> BeamResult:
    """The same search, one input and one hypothesis at a time (for tests and benchmarks)."""
    results = []
    for i in range(batch_size):
        one = reorder(state, torch.tensor([i], device=_device_of(state)))
        results.append(_search_one(step, reorder, one, width, max_length, sos_id, eos_id, pad_id))
    longest = max(r[0].shape[1] for r in results)
    tokens = torch.stack([torch.nn.functional.pad(r[0], (0, longest - r[0].shape[1]), value=pad_id) for r in results])
    merged = BeamResult(
        tokens=tokens,
        lengths=torch.stack([r[1] for r in results]),
        scores=torch.stack([r[2] for r in results]),
        finished=torch.stack([r[3] for r in results]),
    )
    return _sort(merged, length_penalty)


def _search_one(step, reorder, state, width, max_length, sos_id, eos_id, pad_id):  # noqa: ANN001, ANN202
    device = _device_of(state)
    banned = tuple(sorted({pad_id, sos_id}))
    # each hypothesis: (tokens, score, state, finished, length); the start is one hypothesis
    beams = [([], 0.0, state, False, 0)] + [([], float("-inf"), state, False, 0)] * (width - 1)
    for _ in range(max_length):
        rows, states = [], []
        for tokens, score, st, done, _ in beams:
            last = torch.tensor([tokens[-1] if tokens else sos_id], device=device)
            log_probs, new_state = step(last, st)
            lp = _expand(log_probs, torch.tensor([done], device=device), pad_id, banned)[0]
            rows.append(score + lp)
            states.append(new_state)
        vocab = rows[0].shape[0]
        top_scores, flat = torch.cat(rows).topk(width)
        new_beams = []
        for score, index in zip(top_scores.tolist(), flat.tolist()):
            parent, token = divmod(index, vocab)
            tokens, _, _, done, length = beams[parent]
            new_beams.append((tokens + [token], score, states[parent], done or token == eos_id, length + (not done)))
        beams = new_beams
        if all(b[3] for b in beams):
            break
    steps = len(beams[0][0])
    return (
        torch.tensor([b[0] + [pad_id] * (steps - len(b[0])) for b in beams], dtype=torch.long, device=device),
        torch.tensor([b[4] for b in beams], dtype=torch.long, device=device),
        torch.tensor([b[1] for b in beams], device=device),
        torch.tensor([b[3] for b in beams], device=device),
    )


def _device_of(state: object) -> torch.device:
    if isinstance(state, torch.Tensor):
        return state.device
    if isinstance(state, (tuple, list)):
        for item in state:
            if isinstance(item, torch.Tensor):
                return item.device
    return torch.device("cpu")
