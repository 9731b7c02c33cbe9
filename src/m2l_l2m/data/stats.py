"""Corpus statistics before and after the paper's filter (the figures of paper section 5.1)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from m2l_l2m.data.text import tokenize

STAT_KEYS = ("motions", "annotations", "hours", "words", "vocabulary")


@dataclass(frozen=True)
class MotionSummary:
    """What the statistics need of one record: its duration and tokenised annotations."""

    id: str
    duration: float
    annotations: tuple[tuple[str, ...], ...]

    @classmethod
    def of(cls, motion_id: str, duration: float, annotations: Iterable[str]) -> MotionSummary:
        return cls(motion_id, float(duration), tuple(tuple(tokenize(a)) for a in annotations))


def passes_filter(summary: MotionSummary, max_duration: float = 30.0, min_annotations: int = 1) -> bool:
    """The paper's filter: shorter than ``max_duration`` seconds and at least ``min_annotations``."""
    return summary.duration < max_duration and len(summary.annotations) >= min_annotations


def corpus_stats(summaries: Iterable[MotionSummary]) -> dict[str, float | int]:
    """Motions, annotations, hours, words (normalised tokens) and vocabulary size (distinct tokens)."""
    motions = annotations = words = 0
    seconds = 0.0
    vocabulary: set[str] = set()
    for s in summaries:
        motions += 1
        seconds += s.duration
        annotations += len(s.annotations)
        for tokens in s.annotations:
            words += len(tokens)
            vocabulary.update(tokens)
    return {
        "motions": motions,
        "annotations": annotations,
        "hours": round(seconds / 3600.0, 3),
        "words": words,
        "vocabulary": len(vocabulary),
    }


def before_after(
    summaries: list[MotionSummary], max_duration: float = 30.0, min_annotations: int = 1
) -> dict[str, dict[str, float | int]]:
    """``{"before": stats, "after": stats}`` for a list of summaries."""
    kept = [s for s in summaries if passes_filter(s, max_duration, min_annotations)]
    return {"before": corpus_stats(summaries), "after": corpus_stats(kept)}
