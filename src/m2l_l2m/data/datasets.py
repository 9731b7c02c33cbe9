"""Torch datasets over a prepared corpus, the batch type, collation and a length-bucketed sampler."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import torch
from torch.utils.data import Dataset, Sampler

from m2l_l2m.data.corpus import PreparedCorpus
from m2l_l2m.data.mirror import NormalisedMirror, mirror_tokens
from m2l_l2m.data.motion import downsample, downsampled_length, pad_motions, pad_words
from m2l_l2m.data.sharding import world
from m2l_l2m.data.synthetic.spec import KINDS

KIND_INDEX = {kind: k for k, kind in enumerate(KINDS)}
"""A synthetic kind's index in a frame's kind label (:func:`frame_kind_ids`)."""


@dataclass
class Example:
    """One annotation (or one motion) with one down-sampled version of its motion."""

    motion: torch.Tensor  # [T, J] z-scored joints at 10 Hz
    words: list[int]  # SOS w_1 ... w_n EOS
    motion_id: str
    references: list[str]  # every normalised annotation of the motion
    text: str  # the normalised annotation behind ``words``
    step_starts: tuple[int, ...] = ()  # frames of ``motion`` where a step after the first starts
    frame_kinds: tuple[int, ...] = ()  # per frame of ``motion`` its step's kind (KIND_INDEX); () unknown


@dataclass
class MotionLanguageBatch:
    """A padded batch; B examples.

    :ivar motion: [B, T, J+1] float32, z-scored joints then the active flag; zeros after each end.
    :ivar motion_lengths: [B] int64 true lengths (the active steps).
    :ivar words: [B, L] int64 ids, SOS ... EOS then PAD (0).
    :ivar word_lengths: [B] int64, SOS and EOS included.
    :ivar motion_ids: B motion IDs.
    :ivar references: B lists of all normalised annotations of each motion (for corpus BLEU).
    :ivar texts: B normalised annotations behind ``words``.
    :ivar step_starts: [B, T] float32, 1 at the frames where a step after the first starts (a
        synthetic motion of several steps), 0 elsewhere; None where no example has one.
    :ivar frame_kinds: [B, T] int64, each frame's step kind (:data:`KIND_INDEX`), -1 at padding and
        where unknown; None where no example has them.
    """

    motion: torch.Tensor
    motion_lengths: torch.Tensor
    words: torch.Tensor
    word_lengths: torch.Tensor
    motion_ids: list[str]
    references: list[list[str]]
    texts: list[str]
    step_starts: torch.Tensor | None = None
    frame_kinds: torch.Tensor | None = None

    def __len__(self) -> int:
        return len(self.motion_ids)


def step_starts(meta: dict, factor: int, offset: int, frames: int) -> tuple[int, ...]:
    """The frames of a motion down-sampled by ``factor`` from ``offset`` ([frames] long) where each
    step after the first starts, from a synthetic motion's meta (its steps' spans at the recording's
    rate); () for a motion of one action or without the synthetic meta."""
    steps = (meta.get("synthetic") or {}).get("steps") or []
    return tuple(min(frames - 1, max(0, round((s["span"][0] - offset) / factor))) for s in steps[1:])


def frame_kind_ids(meta: dict, factor: int, offset: int, frames: int) -> tuple[int, ...]:
    """Each of the ``frames`` frames' step kind (its index in :data:`KIND_INDEX`, -1 for a kind not
    there) of a motion down-sampled by ``factor`` from ``offset``, from a synthetic motion's meta: its
    kind throughout for one action; for several steps the step that started last at or before the
    frame (:func:`step_starts`). () without the synthetic meta."""
    truth = meta.get("synthetic") or {}
    steps = truth.get("steps") or []
    if not steps:
        return (KIND_INDEX.get(str(truth["kind"]), -1),) * frames if "kind" in truth else ()
    starts, kinds = step_starts(meta, factor, offset, frames), [KIND_INDEX.get(s["kind"], -1) for s in steps]
    return tuple(kinds[bisect_right(starts, t)] for t in range(frames))


class AnnotationDataset(Dataset[Example]):
    """Each annotation of the chosen motions, paired with its motion at each of the given offsets.

    The training set uses all 10 offsets (10 examples per annotation); evaluation uses one.
    """

    def __init__(
        self, corpus: PreparedCorpus, motion_indices: Sequence[int], offsets: Sequence[int], factor: int = 10,
        mirror: NormalisedMirror | None = None,
    ) -> None:  # fmt: skip
        """:param mirror: with it, every item also comes as its mirror image (the motion mirrored,
        "left" and "right" swapped in the sentence), after all the plain items."""
        self.corpus, self.factor, self.mirror = corpus, factor, mirror
        plain = [(m, a, o) for m in motion_indices for a in range(len(corpus.annotations[m])) for o in offsets]
        self.items = [(*item, False) for item in plain] + ([(*item, True) for item in plain] if mirror else [])
        # per (motion, mirrored): its annotations, and their word ids
        self._texts = {(m, False): corpus.annotations[m] for m in motion_indices}
        if mirror:
            self._texts.update({(m, True): [" ".join(mirror_tokens(t.split())) for t in corpus.annotations[m]]
                                for m in motion_indices})  # fmt: skip
        self._encoded = {key: [corpus.vocab.encode(t.split()) for t in texts] for key, texts in self._texts.items()}

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> Example:
        m, a, offset, mirrored = self.items[index]
        c = self.corpus
        motion = downsample(c.joints[m], self.factor, offset)
        references = self._texts[(m, mirrored)]
        return Example(
            motion=self.mirror(motion) if mirrored else motion,
            words=self._encoded[(m, mirrored)][a],
            motion_id=c.motion_ids[m],
            references=references,
            text=references[a],
            step_starts=step_starts(c.meta[m], self.factor, offset, motion.shape[0]),
            frame_kinds=frame_kind_ids(c.meta[m], self.factor, offset, motion.shape[0]),
        )

    def motion_lengths(self) -> list[int]:
        """Down-sampled length of every item (for length bucketing)."""
        return [downsampled_length(self.corpus.joints[m].shape[0], self.factor, o) for m, _, o, _ in self.items]


class MotionDataset(Dataset[Example]):
    """Each motion once, at one offset, with all its references (decoding for corpus BLEU).

    ``words`` and ``text`` carry the motion's first annotation.
    """

    def __init__(self, corpus: PreparedCorpus, motion_indices: Sequence[int], offset: int, factor: int = 10):
        self.corpus, self.indices, self.offset, self.factor = corpus, list(motion_indices), offset, factor

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, index: int) -> Example:
        m, c = self.indices[index], self.corpus
        return Example(
            motion=downsample(c.joints[m], self.factor, self.offset),
            words=c.vocab.encode(c.annotations[m][0].split()),
            motion_id=c.motion_ids[m],
            references=c.annotations[m],
            text=c.annotations[m][0],
        )

    def motion_lengths(self) -> list[int]:
        return [downsampled_length(self.corpus.joints[m].shape[0], self.factor, self.offset) for m in self.indices]


class Collator:
    """Pads a list of examples into a :class:`MotionLanguageBatch` (picklable for worker processes).

    :param pad_to: pad every batch's motions to this many steps (the paper pads to the dataset's
        longest, 300 at 10 Hz); None pads to each batch's longest.
    """

    def __init__(self, pad_to: int | None = None) -> None:
        self.pad_to = pad_to

    def __call__(self, examples: Sequence[Example]) -> MotionLanguageBatch:
        motion, motion_lengths = pad_motions([e.motion for e in examples], self.pad_to)
        words, word_lengths = pad_words([e.words for e in examples])
        starts = None
        if any(e.step_starts for e in examples):
            starts = torch.zeros(motion.shape[:2])
            for i, e in enumerate(examples):
                starts[i, list(e.step_starts)] = 1.0
        kinds = None
        if any(e.frame_kinds for e in examples):
            kinds = torch.full(motion.shape[:2], -1, dtype=torch.int64)
            for i, e in enumerate(examples):
                kinds[i, : len(e.frame_kinds)] = torch.tensor(e.frame_kinds, dtype=torch.int64)
        return MotionLanguageBatch(
            motion=motion,
            motion_lengths=motion_lengths,
            words=words,
            word_lengths=word_lengths,
            motion_ids=[e.motion_id for e in examples],
            references=[list(e.references) for e in examples],
            texts=[e.text for e in examples],
            step_starts=starts,
            frame_kinds=kinds,
        )


class LengthBucketBatchSampler(Sampler[list[int]]):
    """Batches of similar motion length, to cut padding work; shuffled each epoch (seed + epoch).

    Indices are shuffled, cut into pools of ``batch_size * pool_batches``, each pool sorted by length
    and cut into batches, and the batches shuffled. Under torch.distributed, for training
    (``even_ranks``) each rank takes every ``world_size``-th batch, the batch count rounded up by
    repeating batches so that ranks stay in step; for evaluation (``even_ranks=False``) each rank
    batches every ``world_size``-th index, so that no example is seen twice.
    """

    def __init__(
        self,
        lengths: Sequence[int],
        batch_size: int,
        shuffle: bool = True,
        seed: int = 0,
        pool_batches: int = 50,
        drop_last: bool = False,
        even_ranks: bool = True,
        rank: int | None = None,
        world_size: int | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be positive, got {batch_size}")
        self.lengths = list(lengths)
        self.batch_size, self.shuffle, self.seed = batch_size, shuffle, seed
        self.pool_batches, self.drop_last, self.even_ranks = pool_batches, drop_last, even_ranks
        self._rank, self._world_size = rank, world_size  # None: the process group's, read when iterating
        self.epoch = 0

    def _world(self) -> tuple[int, int]:
        rank, world_size = world()
        if self._rank is not None:
            rank = self._rank
        if self._world_size is not None:
            world_size = self._world_size
        return rank, world_size

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def _all_batches(self) -> list[list[int]]:
        g = torch.Generator().manual_seed(self.seed + self.epoch)
        n = len(self.lengths)
        order = torch.randperm(n, generator=g).tolist() if self.shuffle else list(range(n))
        if not self.even_ranks:
            rank, world_size = self._world()
            order = order[rank::world_size]
            n = len(order)
        pool = self.batch_size * self.pool_batches
        batches: list[list[int]] = []
        for start in range(0, n, pool):
            chunk = sorted(order[start : start + pool], key=lambda i: self.lengths[i])
            batches += [chunk[i : i + self.batch_size] for i in range(0, len(chunk), self.batch_size)]
        if self.drop_last:
            batches = [b for b in batches if len(b) == self.batch_size]
        if self.shuffle:
            batches = [batches[i] for i in torch.randperm(len(batches), generator=g).tolist()]
        return batches

    def __iter__(self) -> Iterator[list[int]]:
        rank, world_size = self._world()
        batches = self._all_batches()
        if self.even_ranks and world_size > 1 and batches:
            per_rank = math.ceil(len(batches) / world_size)
            batches = (batches * math.ceil(per_rank * world_size / len(batches)))[: per_rank * world_size]
            batches = batches[rank::world_size]
        yield from batches

    def __len__(self) -> int:
        _, world_size = self._world()
        n = len(self._all_batches())
        return math.ceil(n / world_size) if self.even_ranks and world_size > 1 else n
