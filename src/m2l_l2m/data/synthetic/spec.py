"""What a synthetic motion is: its kind, the parameters language can express, and its subject."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

GAITS = ("walk", "jog", "run")
ARM_KINDS = ("wave", "wipe", "stir", "throw", "raise_arms")
LEG_KINDS = ("kick", "stomp")
KINDS: tuple[str, ...] = (*GAITS, *ARM_KINDS, *LEG_KINDS, "squat", "bow", "jump", "turn", "pushed")
"""The 15 motion kinds."""

SIDES = ("left", "right", "both")
DIRECTIONS = ("forward", "backward", "left", "right", "circle")
SPEEDS = ("slow", "normal", "fast")

# Which parameters each kind carries (None: the kind has no such parameter).
KIND_SIDES: dict[str, tuple[str, ...]] = {
    "wave": SIDES, "wipe": ("left", "right"), "stir": ("left", "right"), "throw": ("left", "right"),
    "raise_arms": SIDES, "kick": ("left", "right"), "stomp": ("left", "right"),
}  # fmt: skip
KIND_DIRECTIONS: dict[str, tuple[str, ...]] = {
    "walk": DIRECTIONS, "jog": DIRECTIONS, "run": ("forward", "circle"),
    "jump": ("forward", "backward"), "turn": ("left", "right"), "pushed": ("forward", "backward"),
}  # fmt: skip
COUNTED_KINDS = ("wave", "wipe", "stir", "throw", "raise_arms", "kick", "stomp", "squat", "bow", "jump")
KIND_WEIGHTS: dict[str, float] = {k: 1.0 for k in KINDS} | {"walk": 2.5, "run": 1.5}


@dataclass(frozen=True)
class Subject:
    """Per-subject variation: body size, movement amplitude and tempo, noise."""

    height: float  # metres
    mass: float  # kilograms
    amplitude: float  # scales every movement
    tempo: float  # scales every frequency
    noise: float  # radians, smooth per-joint wander

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Subject:
        height = float(np.round(rng.uniform(1.55, 1.95), 2))
        return cls(
            height=height,
            mass=float(np.round(rng.uniform(18.0, 30.0) * height**2)),
            amplitude=float(rng.uniform(0.85, 1.15)),
            tempo=float(rng.uniform(0.9, 1.1)),
            noise=float(rng.uniform(0.005, 0.02)),
        )


@dataclass(frozen=True)
class MotionSpec:
    """A motion to generate. Parameters a kind does not carry are None.

    :ivar long: a gait stretched to 30-35 s, so that the paper's 30 s filter has work.
    """

    kind: str
    side: str | None
    direction: str | None
    speed: str
    count: int | None
    subject: Subject
    long: bool = False

    def attributes(self) -> dict[str, str | int | None]:
        """The parameters language can name (kind, side, direction, speed, count)."""
        return {"kind": self.kind, "side": self.side, "direction": self.direction, "speed": self.speed,
                "count": self.count}  # fmt: skip

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def sample(cls, rng: np.random.Generator, p_long: float = 0.0) -> MotionSpec:
        weights = np.array([KIND_WEIGHTS[k] for k in KINDS])
        kind = KINDS[int(rng.choice(len(KINDS), p=weights / weights.sum()))]
        sides, directions = KIND_SIDES.get(kind), KIND_DIRECTIONS.get(kind)
        return cls(
            kind=kind,
            side=str(rng.choice(sides)) if sides else None,
            direction=str(rng.choice(directions)) if directions else None,
            speed=str(rng.choice(SPEEDS, p=[0.25, 0.5, 0.25])),
            count=int(rng.integers(1, 6)) if kind in COUNTED_KINDS else None,
            subject=Subject.sample(rng),
            long=bool(kind == "walk" and rng.random() < p_long * KIND_WEIGHTS["walk"] ** -1 * sum(weights)),
        )
