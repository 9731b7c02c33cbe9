"""Ranked descriptions of motions: beam search over the motion-to-language model."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass

import torch

from m2l_l2m.data.motion import pad_motions
from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, Vocabulary
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.decoding.search import BeamResult, DiscreteSearch
from m2l_l2m.models.decoding_state import reorder_state
from m2l_l2m.models.m2l import MotionToLanguage


@dataclass(frozen=True)
class Description:
    """One ranked description: normalised text and its total log-probability under the model."""

    text: str
    log_prob: float


@torch.no_grad()
def beam_describe(
    model: MotionToLanguage,
    motion: torch.Tensor,
    motion_lengths: torch.Tensor,
    cfg: DescriptionConfig | None = None,
    search: DiscreteSearch = lean_beam_search,
) -> BeamResult:
    """W ranked descriptions (token ids) of a batch of motions [B, T, F] with lengths [B].

    :param cfg: width, maximum length and length penalty (None: the defaults).
    :param search: a search of :mod:`m2l_l2m.decoding.search`'s contract (the plain
        :func:`~m2l_l2m.decoding.beam_search.beam_search` gives the same result, with more work).
    """
    cfg = cfg or DescriptionConfig()
    state = model.initial_state(motion, motion_lengths)
    return search(model.step, reorder_state, state, motion.shape[0], cfg.width, cfg.max_length, SOS_ID, EOS_ID,
                  PAD_ID, cfg.length_penalty)  # fmt: skip


@torch.no_grad()
def describe_many(
    model: MotionToLanguage,
    motions: Sequence[torch.Tensor],
    batch_size: int = 128,
    cfg: DescriptionConfig | None = None,
    workers: int | None = None,
) -> BeamResult:
    """Beam search for many motions, each [T_i, J] (z-scored, without the active flag): the
    results [len(motions), W, L] in the order given, as :func:`beam_describe` gives them batch by
    batch (``tests/decoding/test_describe_many.py``), sooner. Scores agree within float rounding:
    a product's last bits depend on its rows and threads, so a near-tie between two hypotheses
    could in principle go the other way (on 512 motions of a trained model none did).

    Why sooner: decoding is mostly small products, whose cost is per operation, not per row.
    - The motions are batched by length (longest first), so a batch's encoder runs as many steps
      as its own longest motion, not the longest of a random batch.
    - On the CPU, ``workers`` batches are decoded side by side in threads with one torch thread
      each (None: as many as torch has threads; 1 on other devices); one thread per operation and
      two searches beat two threads per operation and one search. torch's thread count is set to
      1 for the call (process-wide) and restored after it.
    """
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, got {batch_size}")
    if not motions:
        raise ValueError("describe_many needs at least one motion")
    device = next(model.parameters()).device
    workers = _workers(workers, device)
    order = sorted(range(len(motions)), key=lambda i: -int(motions[i].shape[0]))
    groups = [order[i : i + batch_size] for i in range(0, len(order), batch_size)]

    def run(group: list[int]) -> BeamResult:
        motion, lengths = pad_motions([motions[i] for i in group])
        return beam_describe(model, motion.to(device), lengths.to(device), cfg)

    if workers > 1 and len(groups) > 1:
        with one_torch_thread(), ThreadPoolExecutor(min(workers, len(groups))) as pool:
            parts = list(pool.map(run, groups))
    else:
        parts = [run(g) for g in groups]
    merged = merge_beam_results(parts)
    inverse = torch.tensor(order).argsort().to(merged.tokens.device)  # sorted position of each motion
    fields = (merged.tokens, merged.lengths, merged.scores, merged.finished)
    return BeamResult(*(t.index_select(0, inverse) for t in fields))


def _workers(workers: int | None, device: torch.device) -> int:
    if workers is None:
        return torch.get_num_threads() if device.type == "cpu" else 1
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    return workers


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """torch's intra-op threads set to 1 for the block (process-wide), restored after it."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def merge_beam_results(parts: Sequence[BeamResult]) -> BeamResult:
    """Results of consecutive batches as one, in order (tokens padded with PAD to the longest)."""
    steps = max(int(p.tokens.shape[-1]) for p in parts)
    pad = lambda t: torch.nn.functional.pad(t, (0, steps - t.shape[-1]), value=PAD_ID)  # noqa: E731
    return BeamResult(
        tokens=torch.cat([pad(p.tokens) for p in parts]),
        lengths=torch.cat([p.lengths for p in parts]),
        scores=torch.cat([p.scores for p in parts]),
        finished=torch.cat([p.finished for p in parts]),
    )


def to_descriptions(result: BeamResult, vocab: Vocabulary) -> list[list[Description]]:
    """B lists of W descriptions, best first."""
    out = []
    for tokens, scores in zip(result.tokens.tolist(), result.scores.tolist()):
        out.append([Description(" ".join(vocab.decode(t)), float(s)) for t, s in zip(tokens, scores)])
    return out


def describe(
    model: MotionToLanguage,
    motion: torch.Tensor,
    motion_lengths: torch.Tensor,
    vocab: Vocabulary,
    cfg: DescriptionConfig | None = None,
) -> list[list[Description]]:
    """Ranked descriptions of each motion of a batch (model in eval mode)."""
    with evaluating(model):
        result = beam_describe(model, motion, motion_lengths, cfg)
    return to_descriptions(result, vocab)


def describe_motions(
    model: MotionToLanguage,
    motions: Sequence[torch.Tensor],
    vocab: Vocabulary,
    batch_size: int = 128,
    cfg: DescriptionConfig | None = None,
) -> list[list[Description]]:
    """Ranked descriptions of many motions, each [T_i, J] (model in eval mode), through
    :func:`describe_many`, in the order given."""
    with evaluating(model):
        result = describe_many(model, motions, batch_size, cfg)
    return to_descriptions(result, vocab)


@contextmanager
def evaluating(model: torch.nn.Module) -> Iterator[None]:
    """``model`` in eval mode for the block, its mode restored after it."""
    was_training = model.training
    model.eval()
    try:
        yield
    finally:
        model.train(was_training)
