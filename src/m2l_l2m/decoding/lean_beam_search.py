"""The beam search of :mod:`~m2l_l2m.decoding.beam_search` with less work for the same result:
what the models decode with.

- The W rows of an input are identical at the start: the first step runs once per input.
- A finished hypothesis is never expanded again, so its row leaves the model's batch (it only
  carries PAD at no cost from then on; fairseq prunes whole finished inputs).

``tests/decoding/test_lean_beam.py`` checks that both give the same hypotheses and scores;
``m2l bench decode`` measures the difference.
"""

from __future__ import annotations

import torch

from m2l_l2m.decoding.search import (
    BeamResult,
    ReorderFn,
    S,
    StepFn,
    beam_result,
    candidate_log_probs,
    check_sizes,
    choose,
    device_of,
    start_beams,
)


def lean_beam_search(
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
) -> BeamResult:
    """The paper's beam search over B inputs x W beams; the arguments of
    :func:`~m2l_l2m.decoding.beam_search.beam_search`, the same result."""
    check_sizes(width, max_length)
    device = device_of(state)
    b, w = batch_size, width
    beams = start_beams(b, w, sos_id, device)
    parents, choices = [], []
    held = None  # the rows (of B*W) whose state is held, in order; None: all of them
    for t in range(max_length):
        if t == 0:  # one step per input, then its state copied to the input's W rows
            log_probs, state = step(beams.tokens[::w], state)
            log_probs = log_probs.repeat_interleave(w, dim=0)
            state = reorder(state, torch.arange(b, device=device).repeat_interleave(w))
        else:
            log_probs, state = step(beams.tokens if held is None else beams.tokens[held], state)
        inputs = (torch.arange(b * w, device=device) if held is None else held) // w
        log_probs = candidate_log_probs(log_probs, t, inputs, w, (sos_id, eos_id, pad_id), min_length, stop_at)
        beams = choose(beams, *_all_rows(*log_probs.topk(w, dim=1), held, b * w, pad_id), pad_id, eos_id)
        parents.append(beams.parent)
        choices.append(beams.tokens)
        if bool(beams.finished.all()):
            break
        if held is None and not bool(beams.finished.any()):
            state = reorder(state, beams.parent)
            continue
        state, held = _drop_finished(state, reorder, beams.parent, beams.finished, held)
    return beam_result(parents, choices, beams, length_penalty)


def _all_rows(
    row_lp: torch.Tensor, row_tokens: torch.Tensor, held: torch.Tensor | None, rows: int, pad_id: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Each held row's top W [H, W] spread to all ``rows``: a row that left the batch is finished
    and offers PAD at no cost."""
    if held is None:
        return row_lp, row_tokens
    w = row_lp.shape[1]
    frozen = torch.full((w,), float("-inf"), device=row_lp.device)
    frozen[0] = 0.0
    all_lp = frozen.expand(rows, w).clone().index_copy_(0, held, row_lp)
    all_tokens = torch.full((rows, w), pad_id, dtype=torch.long, device=row_lp.device).index_copy_(0, held, row_tokens)
    return all_lp, all_tokens


def _drop_finished(
    state: S, reorder: ReorderFn, parent: torch.Tensor, finished: torch.Tensor, held: torch.Tensor | None
) -> tuple[S, torch.Tensor]:
    """The state of the live rows only, and those rows. A live row's parent was live, so it is
    among the rows held."""
    live = torch.nonzero(~finished).reshape(-1)
    if held is None:
        source = parent[live]
    else:
        position = torch.full((finished.shape[0],), -1, dtype=torch.long, device=finished.device)
        position[held] = torch.arange(held.shape[0], device=finished.device)
        source = position[parent[live]]
    return reorder(state, source), live
