"""Ranked descriptions of motions: beam search over the motion-to-language model."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, Vocabulary
from m2l_l2m.decoding.beam import BeamResult, beam_search, beam_search_reference
from m2l_l2m.models.m2l import MotionToLanguage, reorder_state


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
    width: int = 5,
    max_length: int = 40,
    length_penalty: float = 0.0,
    reference: bool = False,
    lean: bool = True,
) -> BeamResult:
    """Beam search for a batch of motions [B, T, F] with lengths [B] (``reference``: per example;
    ``lean``: see :func:`~m2l_l2m.decoding.beam.beam_search`, the same result)."""
    state = model.initial_state(motion, motion_lengths)
    args = (model.step, reorder_state, state, motion.shape[0], width, max_length, SOS_ID, EOS_ID, PAD_ID)
    if reference:
        return beam_search_reference(*args, length_penalty)
    return beam_search(*args, length_penalty, lean=lean)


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
    width: int = 5,
    max_length: int = 40,
    length_penalty: float = 0.0,
) -> list[list[Description]]:
    """Ranked descriptions of each motion of a batch (model in eval mode)."""
    was_training = model.training
    model.eval()
    try:
        result = beam_describe(model, motion, motion_lengths, width, max_length, length_penalty)
    finally:
        model.train(was_training)
    return to_descriptions(result, vocab)
