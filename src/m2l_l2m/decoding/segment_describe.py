"""A motion of several steps described a step at a time (``model.decoding.steps=segments``, with a
describer trained with ``model.net.step_head``): the describer's step head says where the motion's
steps start (:func:`~m2l_l2m.models.step_heads.head_cuts`), each piece is described as a
motion of its own, and the pieces' descriptions are joined in order, rank by rank ("a man walks
forward and then waves"). A motion the head does not cut keeps the description of the whole.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch.nn.utils.rnn import pad_sequence

from m2l_l2m.data.clauses import subject_length
from m2l_l2m.data.text import Vocabulary
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import Description, describe_motions, evaluating
from m2l_l2m.models.m2l import MotionToLanguage
from m2l_l2m.models.step_heads import head_cuts


def join_clauses(clauses: Sequence[str]) -> str:
    """Descriptions of successive steps as one: the later ones without their subject, after "and then".

    >>> join_clauses(["a man walks forward", "a man waves", "someone jumps"])
    'a man walks forward and then waves and then jumps'
    """
    words = clauses[0].split()
    for clause in clauses[1:]:
        tokens = clause.split()
        words += ["and", "then", *tokens[subject_length(tokens) :]]
    return " ".join(words)


def motion_cuts(model: MotionToLanguage, motions: Sequence[torch.Tensor], batch_size: int = 128) -> list[list[int]]:
    """Where each motion [T_i, F] (z-scored, no flag) is cut into its steps, by the step head."""
    cuts: list[list[int]] = []
    with evaluating(model):
        for start in range(0, len(motions), batch_size):
            chunk = motions[start : start + batch_size]
            lengths = torch.tensor([m.shape[0] for m in chunk])
            flagged = [torch.cat([m, m.new_ones(m.shape[0], 1)], dim=1) for m in chunk]  # the active flag
            padded = pad_sequence(flagged, batch_first=True)
            cuts += head_cuts(model.encoder, model.step_head, padded, lengths)
    return cuts


def describe_by_steps(
    model: MotionToLanguage, motions: Sequence[torch.Tensor], whole: list[list[Description]], vocab: Vocabulary,
    cfg: DescriptionConfig | None = None, batch_size: int = 128, cuts: Sequence[Sequence[int]] | None = None,
) -> list[list[Description]]:  # fmt: skip
    """Each motion's W descriptions: ``whole`` (its descriptions as one motion) unless the step
    head cuts it, then its pieces' descriptions joined rank by rank (the log probabilities summed).

    :param motions: N motions [T_i, F] (z-scored, no flag); ``whole``: their N lists of W descriptions.
    :param cuts: the N motions' cuts where they are known (:func:`motion_cuts`), else the head's.
    """
    cuts = motion_cuts(model, motions, batch_size) if cuts is None else cuts
    pieces, owners = [], []
    for n, (motion, cut) in enumerate(zip(motions, cuts)):
        if cut:
            bounds = [0, *cut, motion.shape[0]]
            pieces += [motion[a:b] for a, b in zip(bounds, bounds[1:])]
            owners += [n] * (len(bounds) - 1)
    if not pieces:
        return whole
    described = describe_motions(model, pieces, vocab, batch_size, cfg)
    out = list(whole)
    for n in sorted(set(owners)):
        parts = [d for d, o in zip(described, owners) if o == n]
        out[n] = [Description(join_clauses([p[w].text for p in parts]), sum(p[w].log_prob for p in parts))
                  for w in range(len(parts[0]))]  # fmt: skip
    return out
