"""Drawing a motion of several steps: each step a kind's canvas of :mod:`~m2l_l2m.data.synthetic.animate`,
laid end to end on one timeline, so that the pose, the root position and the heading carry on from
one step to the next."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from m2l_l2m.data.joints import KITML_JOINTS
from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.data.synthetic.animate import (
    _LOWER,
    _MARGIN,
    _UPPER,
    COL,
    DRAW,
    FPS,
    REST_POSE,
    _Canvas,
    _root,
    _wander,
    action_duration,
)
from m2l_l2m.data.synthetic.spec import MotionSpec

STEP_OVERLAP = 0.3
"""Seconds (at most) by which a step's ramp in overlaps the last one's ramp out: the blend."""


@dataclass
class _Timeline:
    """The arrays :func:`_root` integrates, for a motion of several steps laid end to end."""

    n: int
    q: np.ndarray
    heading: np.ndarray
    velocity: np.ndarray
    height_offset: np.ndarray
    pelvis: float


def animate_steps(
    specs: Sequence[MotionSpec], rng: np.random.Generator, turn_angles: Sequence[float | None] | None = None
) -> tuple[MMMMotion, list[tuple[int, int]]]:
    """Draw a motion of several steps (one subject, ``specs[0].subject``): each step a kind with its
    own parameters, the next starting where the last ended (its pose, root position and heading
    carried on), blended over the ramps of both (at most :data:`STEP_OVERLAP` s of overlap).

    :param turn_angles: per step the angle (rad) of a ``turn`` step (None: drawn as a single turn's).
    :return: the motion (100 Hz) and each step's action span in its frames, [start, end).
    """
    if len(specs) < 2:
        raise ValueError(f"a motion of several steps needs at least 2, got {len(specs)}")
    canvases, offsets, spans = [], [], []
    angles = list(turn_angles) if turn_angles is not None else [None] * len(specs)
    position = 0
    for k, spec in enumerate(specs):
        action = action_duration(spec, rng)
        rest = (float(rng.uniform(0.4, 1.0)) if k == 0 else 0.0,
                float(rng.uniform(0.4, 1.0)) if k == len(specs) - 1 else 0.0)  # fmt: skip
        c = _Canvas(spec, rng, rest, action)
        c.turn_angle = angles[k]
        DRAW[spec.kind](c)
        if canvases:
            ramps = min(0.4, canvases[-1].action / 4, action / 4)
            position -= int(round(min(STEP_OVERLAP, ramps) * FPS))
        canvases.append(c)
        offsets.append(position)
        start = position + int(round(rest[0] * FPS))
        spans.append((start, start + int(round(action * FPS))))
        position += c.n
    line = _lay_out(canvases, offsets, position, rng)
    for joint, value in REST_POSE.items():
        line.q[:, COL[joint]] += value
    line.q += rng.normal(0.0, 0.03, size=len(KITML_JOINTS))  # the subject's own stance
    subject = specs[0].subject
    line.q += _wander(line.n, subject.noise, rng)
    q = np.clip(line.q, _LOWER + _MARGIN, _UPPER - _MARGIN)
    root_position, root_rotation = _root(line, rng)  # type: ignore[arg-type]
    motion = MMMMotion(
        joint_names=list(KITML_JOINTS), joint_angles=q.astype(np.float32),
        timesteps=np.round(np.arange(line.n) / FPS, 2), root_position=root_position, root_rotation=root_rotation,
        height=subject.height, mass=subject.mass, name="subject_" + "_".join(s.kind for s in specs),
    )  # fmt: skip
    return motion, spans


def _lay_out(canvases: Sequence[_Canvas], offsets: Sequence[int], n: int, rng: np.random.Generator) -> _Timeline:
    """The steps' joint signals, body-frame velocities and height offsets summed on one timeline;
    each step's change of heading held from its end on, added to the first step's heading."""
    line = _Timeline(n, np.zeros((n, len(KITML_JOINTS))), np.full(n, canvases[0].heading[0]), np.zeros((n, 2)),
                     np.zeros(n), canvases[0].pelvis)  # fmt: skip
    for c, start in zip(canvases, offsets):
        end = start + c.n
        line.q[start:end] += c.q
        line.velocity[start:end] += c.velocity
        line.height_offset[start:end] += c.height_offset
        turned = c.heading - c.heading[0]
        line.heading[start:end] += turned
        line.heading[end:] += turned[-1]
    return line
