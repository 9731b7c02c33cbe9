"""Motions of several steps joined from one motion per step: the clauses' generated motions laid
end to end in the sentence's order, each boundary cross-faded over a few frames.

The motion features are joint angles and the root's body-frame velocities and yaw rate, so a
motion laid after another carries on from where that one went: its root's heading and position
are the integral of the joined velocities (:func:`m2l_l2m.data.root.integrate_root`), and a walk
forward after a turn around walks back.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from m2l_l2m.data.clauses import split_clauses
from m2l_l2m.data.text import PAD_ID, Vocabulary
from m2l_l2m.decoding.config import STEP_JOINS
from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult


def overlap(first: torch.Tensor, second: torch.Tensor, blend: int) -> int:
    """The frames :func:`cross_fade` mixes: ``blend``, at most T1 - 1 and T2 - 1."""
    return max(0, min(blend, first.shape[0] - 1, second.shape[0] - 1))


def cross_fade(first: torch.Tensor, second: torch.Tensor, blend: int) -> torch.Tensor:
    """Frames [T1, F] then [T2, F] -> [T1 + T2 - k, F], the last k frames of ``first`` mixed into
    the first k of ``second`` with weights rising linearly (k = ``blend``, at most T1 - 1 and T2 - 1)."""
    k = overlap(first, second, blend)
    if k == 0:
        return torch.cat([first, second])
    weight = torch.arange(1, k + 1, dtype=first.dtype, device=first.device)[:, None] / (k + 1)
    mixed = (1 - weight) * first[-k:] + weight * second[:k]
    return torch.cat([first[:-k], mixed, second[k:]])


def settle(first: torch.Tensor, second: torch.Tensor, frames: int) -> torch.Tensor:
    """Frames [T1, F] then [T2, F] -> [T1 + T2, F], ``second`` moved to start where ``first`` was
    going (its last frame plus its last change) and the offset faded out over ``frames`` frames
    (a half cosine; 0: no offset), so that no two motions are mixed and no pose jumps."""
    if frames <= 0 or first.shape[0] == 0 or second.shape[0] == 0:
        return torch.cat([first, second])
    going = first[-1] + (first[-1] - first[-2]) if first.shape[0] > 1 else first[-1]
    t = torch.arange(second.shape[0], dtype=second.dtype, device=second.device)
    weight = torch.where(t < frames, 0.5 * (1 + torch.cos(torch.pi * t / frames)), torch.zeros_like(t))
    return torch.cat([first, second + weight[:, None] * (going - second[0])])


def frame_speed(frames: torch.Tensor) -> torch.Tensor:
    """Frames [T, F] -> [T] each frame's largest |change| of a feature to the next frame (the last
    frame repeats the one before), averaged over 3 frames: a wave or a turn on the spot moves few
    features, and a body stands still only when none moves."""
    if frames.shape[0] < 2:
        return frames.new_zeros(frames.shape[0])
    step = (frames[1:] - frames[:-1]).abs().amax(1)
    step = torch.cat([step, step[-1:]])
    padded = torch.cat([step[:1], step, step[-1:]])
    return (padded[:-2] + padded[1:-1] + padded[2:]) / 3


def still_runs(speed: torch.Tensor, below: float) -> list[tuple[int, int]]:
    """Speeds [T] -> the (start, end) spans of the runs of frames with speed below ``below`` that
    touch neither end (a step's rests at its two ends are not holds inside it)."""
    still = (speed < below).tolist()
    spans, start = [], None
    for t, flag in enumerate([*still, False]):
        if flag and start is None:
            start = t
        elif not flag and start is not None:
            spans.append((start, t))
            start = None
    return [(a, b) for a, b in spans if a > 0 and b < len(still)]


def shorten_holds(frames: torch.Tensor, longest: int, below: float) -> torch.Tensor:
    """Frames [T, F] -> [T', F] with each hold inside them (a run of frames whose speed,
    :func:`frame_speed`, is below ``below``, touching neither end) longer than ``longest`` frames
    resampled to ``longest`` frames by linear interpolation: its first and last poses kept, so
    that nothing jumps (0: unchanged)."""
    if longest <= 0:
        return frames
    pieces, last = [], 0
    for a, b in still_runs(frame_speed(frames), below):
        if b - a <= longest:
            continue
        at = torch.linspace(a, b - 1, longest, dtype=frames.dtype, device=frames.device)
        low = at.floor().long().clamp(max=b - 2)
        weight = (at - low)[:, None]
        pieces += [frames[last:a], (1 - weight) * frames[low] + weight * frames[low + 1]]
        last = b
    return torch.cat([*pieces, frames[last:]]) if pieces else frames


def join_pieces(pieces: Sequence[torch.Tensor], blend: int, join: str = "fade") -> tuple[torch.Tensor, list[int]]:
    """Step motions [T_k, F] in order -> the joined motion [T, F] and the frame where each step
    after the first begins (the middle of a cross-fade, the first frame of a settled step).

    :param join: ``fade`` (:func:`cross_fade`) or ``settle`` (:func:`settle`), over ``blend`` frames.
    :raises ValueError: when ``join`` is neither.
    """
    if join not in STEP_JOINS:
        raise ValueError(f"join must be one of {STEP_JOINS}, got {join!r}")
    motion, begins = pieces[0], []
    for piece in pieces[1:]:
        if join == "fade":
            k = overlap(motion, piece, blend)
            begins.append(motion.shape[0] - k + k // 2)
            motion = cross_fade(motion, piece, blend)
        else:
            begins.append(motion.shape[0])
            motion = settle(motion, piece, blend)
    return motion, begins


def compose_steps(
    clauses: SampledBeamResult, owners: Sequence[int], sentences: int, blend: int, rests: torch.Tensor | None = None,
    still: float = 0.0, join: str = "fade", hold: int = 0, hold_speed: float = 0.23,
) -> SampledBeamResult:  # fmt: skip
    """Join each sentence's clause motions, rank by rank: the rank-w motion of a sentence is its
    clauses' rank-w motions in order, its score their scores' sum.

    :param clauses: W motions of each of C clauses: frames [C, W, T, F+1] (the active flag last).
    :param owners: C sentence indices in ``range(sentences)``, each sentence's clauses in order.
    :param blend: frames of each cross-fade (:func:`cross_fade`).
    :param rests: [C, 2] the shares of each clause's motion at rest before and after its action
        (the token model's rest head), or None: where two steps meet, the rest of each is cut
        (a motion of one action stands still before and after it; successive steps do not).
    :param still: where two steps meet, each one's frames at that edge whose speed
        (:func:`frame_speed`) is below ``still`` are cut too (0: none).
    :param join: ``fade`` (:func:`cross_fade` over ``blend`` frames) or ``settle`` (:func:`settle`
        over ``blend`` frames).
    :param hold: each step's holds inside it (speed below ``hold_speed``) longer than this many
        frames shortened to it (:func:`shorten_holds`; 0: kept).
    :returns: frames [B, W, T', F+1] (zeros after each motion's end), lengths, scores and finished
        [B, W], and the joins (the frame where each step after the first begins: the middle of a
        cross-fade, the first frame of a settled step).
    :raises ValueError: when a sentence owns no clause, ``owners`` does not match the clauses or
        ``join`` is neither.
    """
    if join not in STEP_JOINS:
        raise ValueError(f"join must be one of {STEP_JOINS}, got {join!r}")
    if len(owners) != clauses.frames.shape[0]:
        raise ValueError(f"{len(owners)} owners for {clauses.frames.shape[0]} clauses")
    rows = [[c for c, owner in enumerate(owners) if owner == b] for b in range(sentences)]
    if any(not row for row in rows):
        missing = [b for b, r in enumerate(rows) if not r]
        raise ValueError(f"every sentence needs a clause; sentences without one: {missing}")
    width = clauses.frames.shape[1]
    joined: list[list[torch.Tensor]] = []
    joins: list[list[list[int]]] = []
    for row in rows:
        ranks, starts = [], []
        for w in range(width):
            pieces = [_active(clauses, c, w, rests, k > 0, k < len(row) - 1, still) for k, c in enumerate(row)]
            pieces = [shorten_holds(p, hold, hold_speed) for p in pieces]
            motion, begins = join_pieces(pieces, blend, join)
            ranks.append(motion)
            starts.append(begins)
        joined.append(ranks)
        joins.append(starts)
    longest = max(m.shape[0] for ranks in joined for m in ranks)
    frames = clauses.frames.new_zeros(sentences, width, longest, clauses.frames.shape[-1])
    lengths = torch.zeros(sentences, width, dtype=clauses.lengths.dtype, device=clauses.lengths.device)
    for b, ranks in enumerate(joined):
        for w, motion in enumerate(ranks):
            frames[b, w, : motion.shape[0], :-1] = motion
            frames[b, w, : motion.shape[0], -1] = 1.0
            lengths[b, w] = motion.shape[0]
    index = [torch.tensor(row, device=clauses.scores.device) for row in rows]
    scores = torch.stack([clauses.scores[i].sum(0) for i in index])
    finished = torch.stack([clauses.finished[i].all(0) for i in index])
    return SampledBeamResult(frames=frames, lengths=lengths, scores=scores, finished=finished, joins=joins)


def _active(
    clauses: SampledBeamResult, c: int, w: int, rests: torch.Tensor | None, cut_before: bool, cut_after: bool,
    still: float = 0.0,
) -> torch.Tensor:  # fmt: skip
    """Clause c's rank-w frames [T, F] (the flag dropped), less its rests where another step meets
    it, and less the still frames left at that edge (speed below ``still``; one frame kept at least)."""
    n = int(clauses.lengths[c, w])
    start, end = 0, n
    if rests is not None:
        before, after = (rests[c].clamp(0.0, 1.0) * n).floor().long().tolist()
        start = before if cut_before else 0
        end = max(start + 1, n - after if cut_after else n)
    frames = clauses.frames[c, w, start:end, :-1]
    if still > 0 and (cut_before or cut_after):
        moving = torch.nonzero(frame_speed(frames) >= still).flatten()
        if len(moving) == 0:
            return frames[:1]
        first = int(moving[0]) if cut_before else 0
        last = int(moving[-1]) + 1 if cut_after else frames.shape[0]
        frames = frames[first:last]
    return frames


def sentence_clauses(
    vocab: Vocabulary, words: torch.Tensor, word_lengths: torch.Tensor, openers: frozenset[str]
) -> tuple[tuple[torch.Tensor, torch.Tensor], list[int]]:
    """B encoded sentences [B, L] with lengths [B] -> their clauses (:func:`split_clauses`) encoded
    the same way, ids [C, L'] (SOS and EOS around each, PAD after) with lengths [C], and the C
    clauses' sentence indices."""
    encoded, owners = [], []
    for b in range(words.shape[0]):
        tokens = vocab.decode(words[b, : int(word_lengths[b])].tolist())
        for clause in split_clauses(tokens, openers):
            encoded.append(vocab.encode(clause))
            owners.append(b)
    longest = max(len(ids) for ids in encoded)
    ids = torch.full((len(encoded), longest), PAD_ID, dtype=words.dtype, device=words.device)
    for c, row in enumerate(encoded):
        ids[c, : len(row)] = torch.tensor(row, dtype=words.dtype)
    lengths = torch.tensor([len(row) for row in encoded], dtype=word_lengths.dtype, device=word_lengths.device)
    return (ids, lengths), owners


def with_rows(base: SampledBeamResult, rows: Sequence[int], replacement: SampledBeamResult) -> SampledBeamResult:
    """``base`` with its sentences ``rows`` replaced by ``replacement``'s, in order (frames padded
    with zeros to the longer of the two; the joins ``replacement``'s, ``[]`` for the other rows)."""
    longest = max(base.frames.shape[2], replacement.frames.shape[2])
    frames = base.frames.new_zeros(*base.frames.shape[:2], longest, base.frames.shape[-1])
    frames[:, :, : base.frames.shape[2]] = base.frames
    index = torch.tensor(list(rows), device=base.frames.device)
    frames[index] = 0.0
    frames[index, :, : replacement.frames.shape[2]] = replacement.frames
    lengths, scores, finished = base.lengths.clone(), base.scores.clone(), base.finished.clone()
    lengths[index], scores[index], finished[index] = replacement.lengths, replacement.scores, replacement.finished
    joins = [[[] for _ in range(base.frames.shape[1])] for _ in range(base.frames.shape[0])]
    for row, replaced in zip(rows, replacement.joins or [], strict=False):
        joins[row] = replaced
    return SampledBeamResult(frames=frames, lengths=lengths, scores=scores, finished=finished, joins=joins)
