"""The steps of the training motions of several steps as examples of their own (``data.step_clauses``):
each step's frames paired with the clause that names it, for a model that writes a sentence of
several steps a clause at a time (the token model's ``generation.steps=clauses``).

A caption is cut by the input's own clause splitter (:func:`m2l_l2m.data.clauses.split_clauses`),
and its clauses are taken for the steps only where there are as many of them as the motion has
steps (the others are counted, not guessed). A step's frames run from where it starts to where it
ends in the synthetic meta's spans, the first step's from the motion's start and the last's to its
end: a step between two others has no rest of its own, as the clauses' motions are joined
(:func:`m2l_l2m.decoding.step_composition.compose_steps` cuts the rests where two steps meet).
"""

from __future__ import annotations

from collections.abc import Sequence

from torch.utils.data import Dataset

from m2l_l2m.data.clauses import split_clauses
from m2l_l2m.data.corpus import PreparedCorpus
from m2l_l2m.data.datasets import KIND_INDEX, AnnotationDataset, Example
from m2l_l2m.data.motion import downsample, downsampled_length


def step_bounds(spans: Sequence[Sequence[int]], frames: int) -> list[tuple[int, int]]:
    """(start, end) frames of each step of a motion of ``frames`` frames from its steps' spans: the
    first from 0, the last to ``frames``.

    :raises ValueError: for a span that is empty or outside the motion.
    """
    bounds = []
    for k, (start, end) in enumerate(spans):
        if not 0 <= start < end <= frames:
            raise ValueError(f"step {k}'s span [{start}, {end}) is not within the motion's {frames} frames")
        bounds.append((0 if k == 0 else int(start), frames if k == len(spans) - 1 else int(end)))
    return bounds


class StepClauseDataset(Dataset[Example]):
    """Each step of the chosen motions of several steps with its clause of each annotation, at each
    of the given offsets.

    :ivar skipped: annotations whose clauses are not as many as their motion's steps.
    """

    def __init__(
        self, corpus: PreparedCorpus, motion_indices: Sequence[int], offsets: Sequence[int], factor: int,
        openers: frozenset[str],
    ) -> None:  # fmt: skip
        self.corpus, self.factor = corpus, factor
        self.items: list[tuple[int, int, int, int, int, int]] = []  # motion, start, end, clause, offset, kind
        self.clauses: list[str] = []
        self.skipped = 0
        for m in motion_indices:
            steps = (corpus.meta[m].get("synthetic") or {}).get("steps") or []
            if len(steps) < 2:
                continue
            bounds = step_bounds([s["span"] for s in steps], corpus.joints[m].shape[0])
            for text in corpus.annotations[m]:
                clauses = split_clauses(text.split(), openers)
                if len(clauses) != len(steps):
                    self.skipped += 1
                    continue
                for (start, end), clause, step in zip(bounds, clauses, steps):
                    self.clauses.append(" ".join(clause))
                    kind = KIND_INDEX.get(step["kind"], -1)
                    self.items += [(m, start, end, len(self.clauses) - 1, o, kind) for o in offsets]
        self._encoded = [corpus.vocab.encode(c.split()) for c in self.clauses]

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> Example:
        m, start, end, clause, offset, kind = self.items[index]
        text = self.clauses[clause]
        motion = downsample(self.corpus.joints[m][start:end], self.factor, offset)
        return Example(motion=motion, words=self._encoded[clause], motion_id=self.corpus.motion_ids[m],
                       references=[text], text=text, frame_kinds=(kind,) * motion.shape[0])  # fmt: skip

    def motion_lengths(self) -> list[int]:
        return [downsampled_length(end - start, self.factor, o) for _, start, end, _, o, _ in self.items]


class TrainingExamples(Dataset[Example]):
    """The training annotations, then each step of the motions of several steps with its clause."""

    def __init__(self, annotations: AnnotationDataset, steps: StepClauseDataset) -> None:
        self.annotations, self.steps = annotations, steps

    def __len__(self) -> int:
        return len(self.annotations) + len(self.steps)

    def __getitem__(self, index: int) -> Example:
        if index < len(self.annotations):
            return self.annotations[index]
        return self.steps[index - len(self.annotations)]

    def motion_lengths(self) -> list[int]:
        return [*self.annotations.motion_lengths(), *self.steps.motion_lengths()]
