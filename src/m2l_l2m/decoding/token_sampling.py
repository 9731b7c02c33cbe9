"""Top-k / nucleus sampling over discrete tokens: W varied sequences per input, ranked by their
exact log probability under the model.

It takes a decoder through the same two functions as :func:`~m2l_l2m.decoding.beam_search.beam_search`
(``step(tokens [N], state) -> (log_probs [N, V], state)`` and ``reorder(state, index) -> state``),
so it serves any discrete decoder: motion tokens or words.
"""

from __future__ import annotations

import torch

from m2l_l2m.decoding.search import (
    BeamResult,
    ReorderFn,
    S,
    StepFn,
    check_sizes,
    device_of,
    limit_lengths,
    sort_hypotheses,
)


def truncated_distribution(log_probs: torch.Tensor, temperature: float, top_k: int, top_p: float) -> torch.Tensor:
    """The distribution to sample from, [N, V] probabilities: log-probabilities [N, V] divided by
    ``temperature``, cut to the ``top_k`` most likely tokens (0: all) and then to the smallest set
    whose probability reaches ``top_p`` (1: all; the most likely token always stays), renormalised."""
    logits = log_probs / temperature
    if 0 < top_k < logits.shape[-1]:
        kth = logits.topk(top_k, dim=-1).values[:, -1:]
        logits = logits.masked_fill(logits < kth, float("-inf"))
    probs = torch.softmax(logits, dim=-1)
    if top_p < 1.0:
        sorted_probs, order = probs.sort(dim=-1, descending=True)
        before = sorted_probs.cumsum(-1) - sorted_probs  # probability of the tokens ranked above
        keep_sorted = before < top_p
        keep = torch.zeros_like(keep_sorted).scatter(-1, order, keep_sorted)
        probs = probs * keep
        probs = probs / probs.sum(-1, keepdim=True)
    return probs


def sample_search(
    step: StepFn, reorder: ReorderFn, state: S, batch_size: int, width: int, max_length: int, sos_id: int,
    eos_id: int, pad_id: int = 0, temperature: float = 1.0, top_k: int = 0, top_p: float = 1.0, seed: int = 0,
    length_penalty: float = 0.0, min_length: int | torch.Tensor = 1, stop_at: torch.Tensor | None = None,
    repeat_penalty: float = 0.0,
) -> BeamResult:  # fmt: skip
    """W independent samples per input, best first by (length-normalised) log probability.

    Each step's draw uses a generator seeded by (``seed``, step) on the CPU, so a call is
    reproducible on any device. The scores are the model's own log probabilities of the sampled
    tokens (not those of the truncated distribution), so samples rank as the beam's hypotheses do.

    :param min_length: tokens before EOS may be drawn (EOS is refused before); an int or [B].
    :param stop_at: [B] per input the step at which EOS is the only choice (None: ``max_length`` only).
    :param repeat_penalty: subtracted from the log probability of the token drawn at the step
        before, in the distribution sampled from only (0: none): an autoregressive decoder repeats
        its last token more often than its training sequences do.
    """
    check_sizes(width, max_length)
    if temperature <= 0 or top_k < 0 or not 0.0 < top_p <= 1.0 or repeat_penalty < 0:
        raise ValueError(f"need temperature > 0, top_k >= 0, 0 < top_p <= 1 and repeat_penalty >= 0; got "
                         f"{temperature}, {top_k}, {top_p}, {repeat_penalty}")  # fmt: skip
    device = device_of(state)
    rows = batch_size * width
    inputs = torch.arange(batch_size, device=device).repeat_interleave(width)
    state = reorder(state, inputs)
    last = torch.full((rows,), sos_id, dtype=torch.long, device=device)
    finished = torch.zeros(rows, dtype=torch.bool, device=device)
    lengths = torch.zeros(rows, dtype=torch.long, device=device)
    scores = torch.zeros(rows, device=device)
    tokens = []
    for t in range(max_length):
        log_probs, state = step(last, state)
        log_probs = log_probs.float().clone()
        log_probs[:, [pad_id, sos_id]] = float("-inf")
        limit_lengths(log_probs, t, inputs, eos_id, min_length, stop_at)
        penalised = _penalised(log_probs, last, t, repeat_penalty)
        drawn = _draw(truncated_distribution(penalised, temperature, top_k, top_p), seed, t)
        drawn = drawn.masked_fill(finished, pad_id)
        gained = log_probs.gather(1, drawn[:, None])[:, 0]
        scores = scores + torch.where(finished, torch.zeros_like(gained), gained)
        lengths = lengths + (~finished).long()
        finished = finished | (drawn == eos_id)
        tokens.append(drawn)
        last = drawn
        if bool(finished.all()):
            break
    shape = (batch_size, width)
    result = BeamResult(torch.stack(tokens, 1).reshape(*shape, -1), lengths.reshape(shape), scores.reshape(shape),
                        finished.reshape(shape))  # fmt: skip
    return sort_hypotheses(result, length_penalty)


def _penalised(log_probs: torch.Tensor, last: torch.Tensor, step: int, penalty: float) -> torch.Tensor:
    """Log probabilities [N, V] with ``penalty`` taken from each row's ``last`` [N] token (from the
    second step: the first ``last`` is the start token)."""
    if step == 0 or penalty == 0:
        return log_probs
    return log_probs.scatter_add(1, last[:, None], log_probs.new_full((log_probs.shape[0], 1), -penalty))


def _draw(probs: torch.Tensor, seed: int, step: int) -> torch.Tensor:
    """One token per row [N] from ``probs`` [N, V], drawn on the CPU with a generator seeded by
    (``seed``, ``step``), so that the draw does not depend on the device; on ``probs``' device."""
    generator = torch.Generator().manual_seed(seed * 1_000_003 + step)
    return torch.multinomial(probs.cpu(), 1, generator=generator)[:, 0].to(probs.device)
