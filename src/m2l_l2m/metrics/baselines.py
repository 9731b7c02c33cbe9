"""Reference points for motion-to-language BLEU: a constant answer, and nearest-neighbour retrieval."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import torch


def most_frequent_sentence(train_annotations: Sequence[Sequence[str]]) -> str:
    """The training set's most frequent normalised annotation (ties: alphabetical)."""
    counts = Counter(a for annotations in train_annotations for a in annotations)
    return min(counts, key=lambda s: (-counts[s], s))


def motion_features(motion: torch.Tensor) -> torch.Tensor:
    """A fixed-size summary of a [T, J] z-scored motion: per-joint mean and std over time, [2J]."""
    return torch.cat([motion.mean(0), motion.std(0, unbiased=False)])


def nearest_neighbour_descriptions(
    query_motions: Sequence[torch.Tensor],
    train_motions: Sequence[torch.Tensor],
    train_annotations: Sequence[Sequence[str]],
    exclude: Sequence[int | None] | None = None,
) -> list[str]:
    """For each query, the first annotation of the training motion with the closest features.

    :param exclude: per query, a training index it may not pick (itself, for leave-one-out), or None.
    """
    train = torch.stack([motion_features(m) for m in train_motions])
    query = torch.stack([motion_features(m) for m in query_motions])
    distances = torch.cdist(query, train)
    for q, skip in enumerate(exclude or []):
        if skip is not None:
            distances[q, skip] = float("inf")
    nearest = distances.argmin(dim=1)
    return [train_annotations[int(i)][0] for i in nearest]
