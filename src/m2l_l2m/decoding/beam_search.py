"""The paper's beam search (section 4.2), batched: every row of every input at every step.

W hypotheses per input; at each step every live hypothesis is expanded over the vocabulary and the
W best of the W*V candidates survive; a hypothesis that emits EOS is finished and kept aside
unchanged (it competes with its final score and is never expanded again); the search ends when
all W are finished or at the maximum length. A hypothesis's score is the sum of its step
log-probabilities, EOS included. The contract: :mod:`m2l_l2m.decoding.search`.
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
    min_length: int | torch.Tensor = 0,
    stop_at: torch.Tensor | None = None,
) -> BeamResult:
    """All B inputs and W beams advance together as B*W rows, every row at every step (finished
    rows carry PAD at no cost).

    :param state: the decoding state of the B inputs (rows in input order); it is expanded to
        B*W rows here and reordered by index after each step.
    :param length_penalty: alpha of :func:`~m2l_l2m.decoding.search.length_normalised` for the
        final ranking (0: off, as the paper).
    :param min_length: EOS is refused at the first ``min_length`` steps (0: never refused); a
        tensor [B] gives each input its own.
    :param stop_at: [B] per input the step at which EOS is the only choice (None: ``max_length`` only).
    """
    check_sizes(width, max_length)
    device = device_of(state)
    inputs = torch.arange(batch_size * width, device=device) // width
    state = reorder(state, inputs)
    beams = start_beams(batch_size, width, sos_id, device)
    parents, choices = [], []
    for t in range(max_length):
        log_probs, state = step(beams.tokens, state)
        log_probs = candidate_log_probs(log_probs, t, inputs, width, (sos_id, eos_id, pad_id), min_length, stop_at)
        beams = choose(beams, *log_probs.topk(width, dim=1), pad_id, eos_id)
        parents.append(beams.parent)
        choices.append(beams.tokens)
        if bool(beams.finished.all()):
            break
        state = reorder(state, beams.parent)
    return beam_result(parents, choices, beams, length_penalty)
