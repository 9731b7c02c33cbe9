"""Does language to motion write the steps its sentence names, in order? The step reader (fit on
the recorded training motions) reads each rank-1 generated motion, and the recording of the same
sentence as the ceiling, against the steps the sentence names (read as the evaluation reads
descriptions), for orders seen in training and held out of it; and the jerk at the step boundaries
the reader finds, generated against recorded."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from m2l_l2m.metrics.step_reader import StepReader, runs
from m2l_l2m.metrics.transitions import boundaries, transition_jerk


@dataclass(frozen=True)
class StepSentence:
    """One sentence of several steps: the kinds it names in order, whether its order is held out of
    training, its recording and its rank-1 generated motion (numpy [T, F], z-scored, 10 Hz)."""

    named: list[str]
    held_out: bool
    recorded: np.ndarray
    generated: np.ndarray | None = None


def step_sentence(truth: dict[str, Any] | None, text: str, recorded: np.ndarray) -> StepSentence | None:
    """The sentence ``text`` of a motion with synthetic ``truth`` as a :class:`StepSentence` (its
    recording ``recorded`` [T, F]), or None unless the motion is of several steps and the sentence
    names two or more (read as descriptions are read)."""
    if not truth or not truth.get("steps"):
        return None
    from m2l_l2m.data.synthetic.language import read_steps

    named = [s["kind"] for s in read_steps(text)]
    return StepSentence(named, bool(truth.get("held_out")), recorded) if len(named) >= 2 else None


def step_generation_figures(reader: StepReader, sentences: list[StepSentence]) -> dict[str, Any]:
    """``{group: {"n", "generated", "recorded"}, "transitions": {"generated"|"recorded": {"peak",
    "area"}}}`` for the groups ``seen`` and ``held_out``: the share of sentences whose motion reads
    as the sentence's steps in order (None for a group without sentences); the jerk's means over
    the motions with a boundary.

    :raises ValueError: for a sentence without its generated motion.
    """
    if any(s.generated is None for s in sentences):
        raise ValueError("every sentence needs its generated motion")
    hits: dict[str, dict[str, list[bool]]] = {g: {"generated": [], "recorded": []} for g in ("seen", "held_out")}
    jerks: dict[str, list[dict]] = {"generated": [], "recorded": []}
    for sentence in sentences:
        group = hits["held_out" if sentence.held_out else "seen"]
        for name in ("generated", "recorded"):
            found = runs(reader.frame_kinds(getattr(sentence, name)), reader.min_run)
            group[name].append([kind for kind, _ in found] == sentence.named)
            jerks[name].append(transition_jerk(getattr(sentence, name), boundaries([n for _, n in found])))
    out: dict[str, Any] = {group: {"n": len(h["generated"]), **{k: _share(v) for k, v in h.items()}}
                           for group, h in hits.items()}  # fmt: skip
    out["transitions"] = {name: {key: _mean([r[key] for r in rows]) for key in ("peak", "area")}
                          for name, rows in jerks.items()}  # fmt: skip
    return out


def _share(hits: list[bool]) -> float | None:
    return round(float(np.mean(hits)), 4) if hits else None


def _mean(values: list[float | None]) -> float | None:
    real = [v for v in values if v is not None]
    return round(float(np.mean(real)), 3) if real else None


def has_steps(corpus: Any) -> bool:
    """Whether any motion of the corpus is of several steps (synthetic ``_steps`` presets)."""
    return any((meta.get("synthetic") or {}).get("steps") for meta in corpus.meta)
