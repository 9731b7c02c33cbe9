"""Motions of several steps: which steps follow one another, and which orders are held out.

A motion of several steps is 2 or 3 of the single kinds, each with its own parameters, one subject
throughout; the same kind never follows itself. The paper's test of generalisation permutes the
order of the steps: :data:`HELD_OUT_PAIRS` are ordered pairs that no training or validation motion
makes (their reverse and each step alone stay in training), :data:`HELD_OUT_TRIPLES` 3-step orders
whose pairs all occur in training but never in that order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from m2l_l2m.data.synthetic.spec import KINDS, MotionSpec

STEP_COUNTS = (2, 3)
STEP_COUNT_WEIGHTS = (0.7, 0.3)
TURN_AROUND = float(np.pi)
"""The angle of a turn that "turns around"; a sequence's turn is that or a quarter turn."""

HELD_OUT_PAIRS: tuple[tuple[str, str], ...] = (
    ("walk", "wave"), ("turn", "jump"), ("squat", "walk"), ("kick", "turn"), ("run", "bow"),
    ("wipe", "stomp"), ("jog", "raise_arms"), ("throw", "squat"),
)  # fmt: skip
HELD_OUT_TRIPLES: tuple[tuple[str, str, str], ...] = (
    ("walk", "turn", "run"), ("wave", "walk", "squat"), ("jump", "walk", "turn"),
)  # fmt: skip


def is_held_out(kinds: Sequence[str]) -> bool:
    """Whether an order of steps is kept out of training and validation: one of its adjacent pairs
    is held out, or it is a held-out 3-step order."""
    pairs = set(zip(kinds, kinds[1:]))
    return bool(pairs & set(HELD_OUT_PAIRS)) or tuple(kinds) in HELD_OUT_TRIPLES


def sample_steps(first: MotionSpec, rng: np.random.Generator) -> tuple[list[MotionSpec], list[float | None]]:
    """The steps of a motion that starts with ``first`` (its subject throughout, no step stretched
    past 30 s) and each turn's angle: a turn around or a quarter turn, half and half."""
    count = int(rng.choice(STEP_COUNTS, p=STEP_COUNT_WEIGHTS))
    steps = [replace(first, long=False)]
    while len(steps) < count:
        spec = MotionSpec.sample(rng)
        if spec.kind != steps[-1].kind:
            steps.append(replace(spec, subject=first.subject, long=False))
    angles = [(TURN_AROUND if rng.random() < 0.5 else TURN_AROUND / 2) if s.kind == "turn" else None for s in steps]
    return steps, angles


def step_records(steps: Sequence[MotionSpec], angles: Sequence[float | None],
                 spans: Sequence[tuple[int, int]]) -> list[dict]:  # fmt: skip
    """Each step's parameters, its turn angle in degrees (turns only) and its frame span at 100 Hz."""
    out = []
    for spec, angle, (start, end) in zip(steps, angles, spans, strict=True):
        record = {**spec.attributes(), "span": [int(start), int(end)]}
        if angle is not None:
            record["angle"] = round(float(np.degrees(angle)))
        out.append(record)
    return out


def sequence_kind(steps: Sequence[str]) -> str:
    """The label of an order of steps, ``walk+turn+walk``: what per-kind tables show for it."""
    unknown = [k for k in steps if k not in KINDS]
    if unknown:
        raise ValueError(f"unknown kinds {unknown}")
    return "+".join(steps)
