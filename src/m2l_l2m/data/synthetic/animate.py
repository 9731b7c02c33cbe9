"""A small procedural animation model: a :class:`MotionSpec` in, an MMM motion at 100 Hz out.

Each kind drives a few coordinated joints with smooth periodic or bump-shaped signals inside an
action window; a rest pose comes before and after, blended in and out. Per subject the amplitude,
tempo, a static pose offset and a smooth per-joint wander vary. Root position (mm) and rotation
(rad, yaw in the last component) follow the movement: gaits travel, jumps rise, squats sink.
Where the direction is named, the joint angles carry it too, as in real recordings (generator
version 3): a sidestep leads with the leg on its side and leans into it, a circle leans inwards, a
jump backwards keeps the arms low and leans back.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from m2l_l2m.data.joints import JOINT_LIMITS, KITML_JOINTS, KITML_JOINTS_SHORT
from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.data.synthetic.spec import MotionSpec

FPS = 100
COL = {name: i for i, name in enumerate(KITML_JOINTS_SHORT)}
_LOWER = np.array([lo for lo, _ in JOINT_LIMITS])
_UPPER = np.array([hi for _, hi in JOINT_LIMITS])
_MARGIN = 1e-3

REST_POSE = {"LKx": -0.05, "RKx": -0.05, "LEx": 0.15, "REx": 0.15, "LSy": 0.12, "RSy": 0.12}

# Gait parameters: cycles per second by speed, stride length (m per cycle at 1.75 m height),
# hip/knee/ankle/shoulder amplitudes, knee and elbow bias, torso lean, vertical bob (mm).
GAIT = {
    "walk": dict(freq=(0.65, 0.9, 1.1), stride=1.4, hip=0.35, knee=0.6, knee0=0.05, ankle=0.2, arm=0.3,
                 elbow=0.2, lean=0.02, bob=15.0),
    "jog": dict(freq=(1.1, 1.3, 1.5), stride=1.8, hip=0.5, knee=1.1, knee0=0.3, ankle=0.3, arm=0.45,
                elbow=1.2, lean=0.08, bob=40.0),
    "run": dict(freq=(1.4, 1.6, 1.8), stride=2.4, hip=0.75, knee=1.5, knee0=0.3, ankle=0.35, arm=0.6,
                elbow=1.4, lean=0.15, bob=55.0),
}  # fmt: skip
# Seconds per repetition by speed, for the counted kinds.
REP_PERIOD = {
    "wave": (0.8, 0.5, 0.33), "wipe": (1.6, 1.1, 0.7), "stir": (1.4, 1.0, 0.6), "throw": (2.4, 1.8, 1.3),
    "raise_arms": (3.0, 2.0, 1.4), "kick": (2.2, 1.6, 1.1), "stomp": (1.6, 1.1, 0.75),
    "squat": (3.0, 2.0, 1.4), "bow": (3.0, 2.2, 1.5), "jump": (2.0, 1.4, 1.0),
}  # fmt: skip
SPEED_INDEX = {"slow": 0, "normal": 1, "fast": 2}


class _Canvas:
    """Mutable arrays of one motion being drawn; ``tau`` is time inside the action window."""

    def __init__(self, spec: MotionSpec, rng: np.random.Generator, rest: tuple[float, float], action: float):
        self.spec, self.rng = spec, rng
        self.n = motion_frames(rest, action)
        t = np.arange(self.n) / FPS
        self.tau = t - rest[0]
        self.action = action
        self.env = _envelope(self.tau, action, ramp=min(0.4, action / 4))
        self.inside = (self.tau >= 0) & (self.tau <= action)
        self.q = np.zeros((self.n, len(KITML_JOINTS)))
        s = spec.subject
        self.amp, self.tempo = s.amplitude, s.tempo
        self.heading = np.full(self.n, rng.uniform(-np.pi, np.pi))
        self.velocity = np.zeros((self.n, 2))  # mm/s in the body frame: (forward, left)
        self.height_offset = np.zeros(self.n)  # mm
        self.pelvis = 1000.0 * 0.53 * s.height
        self.turn_angle: float | None = None  # a turn's angle (rad) where a sequence sets it; else drawn

    def add(self, joint: str, signal: np.ndarray | float) -> None:
        self.q[:, COL[joint]] += signal

    def sides(self) -> list[str]:
        side = self.spec.side
        return ["L", "R"] if side == "both" else ["L" if side == "left" else "R"]

    def period(self) -> float:
        return REP_PERIOD[self.spec.kind][SPEED_INDEX[self.spec.speed]] / self.tempo

    def reps(self, shape: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
        """Phase 0..1 inside each repetition mapped through ``shape`` (a raised cosine by default)."""
        phase = np.clip(self.tau / self.period(), 0, self.spec.count or 1)
        frac = np.where(self.inside, phase - np.floor(phase), 0.0)
        frac[phase >= (self.spec.count or 1)] = 0.0
        return shape(frac) if shape is not None else 0.5 * (1 - np.cos(2 * np.pi * frac))


def _envelope(tau: np.ndarray, action: float, ramp: float) -> np.ndarray:
    """0 at rest, 1 inside the action, smoothstep ramps of ``ramp`` seconds at both ends."""
    rise = np.clip(tau / ramp, 0, 1)
    fall = np.clip((action - tau) / ramp, 0, 1)
    x = np.minimum(rise, fall)
    return x * x * (3 - 2 * x)


def motion_frames(rest: tuple[float, float], action: float) -> int:
    """Frames of a motion with rest poses of ``rest`` seconds before and after ``action`` seconds."""
    return int(round((rest[0] + action + rest[1]) * FPS))


def action_duration(spec: MotionSpec, rng: np.random.Generator) -> float:
    """Seconds of movement between the rest poses."""
    tempo = spec.subject.tempo
    if spec.kind in GAIT:
        if spec.long:
            return float(rng.uniform(29.0, 34.0))
        freq = GAIT[spec.kind]["freq"][SPEED_INDEX[spec.speed]] * tempo
        cycles = rng.uniform(5.0, 9.0) if spec.direction == "circle" else rng.uniform(1.5, 5.0)
        return float(cycles / freq)
    if spec.kind == "turn":
        return float(rng.uniform(1.2, 2.0) * (1.4, 1.0, 0.7)[SPEED_INDEX[spec.speed]] / tempo)
    if spec.kind == "pushed":
        return float(rng.uniform(1.5, 2.5))
    period = REP_PERIOD[spec.kind][SPEED_INDEX[spec.speed]] / tempo
    lead = 1.0 if spec.kind == "wave" else 0.0  # the arm goes up before waving and down after
    return float((spec.count or 1) * period + lead)


def animate(spec: MotionSpec, rng: np.random.Generator) -> MMMMotion:
    """Draw one motion (float32 joint angles inside the joint limits, 100 Hz)."""
    action = action_duration(spec, rng)
    rest = (float(rng.uniform(0.4, 1.0)), float(rng.uniform(0.4, 1.0)))
    c = _Canvas(spec, rng, rest, action)
    for joint, value in REST_POSE.items():
        c.add(joint, value)
    c.q += rng.normal(0.0, 0.03, size=len(KITML_JOINTS))  # the subject's own stance
    DRAW[spec.kind](c)
    c.q += _wander(c.n, spec.subject.noise, rng)
    q = np.clip(c.q, _LOWER + _MARGIN, _UPPER - _MARGIN)
    root_position, root_rotation = _root(c, rng)
    return MMMMotion(
        joint_names=list(KITML_JOINTS),
        joint_angles=q.astype(np.float32),
        timesteps=np.round(np.arange(c.n) / FPS, 2),
        root_position=root_position,
        root_rotation=root_rotation,
        height=spec.subject.height,
        mass=spec.subject.mass,
        name=f"subject_{spec.kind}",
    )


def _wander(n: int, scale: float, rng: np.random.Generator) -> np.ndarray:
    """[n, J] smooth noise: three random low-frequency sinusoids per joint."""
    t = np.arange(n)[:, None] / FPS
    out = np.zeros((n, len(KITML_JOINTS)))
    for _ in range(3):
        freq = rng.uniform(0.1, 1.2, size=len(KITML_JOINTS))
        phase = rng.uniform(0, 2 * np.pi, size=len(KITML_JOINTS))
        out += scale / 3 * np.sin(2 * np.pi * freq * t + phase)
    return out


def _root(c: _Canvas, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the body-frame velocity along the heading: [n, 3] mm and [n, 3] rad.

    In the MMM body frame x points to the body's right and y forward, and the root rotation is
    Rz(yaw) Ry(pitch) Rx(roll): a body with yaw h faces (-sin h, cos h) and its left is (-cos h, -sin h).
    """
    fwd = np.stack([-np.sin(c.heading), np.cos(c.heading)], 1)
    left = np.stack([-np.cos(c.heading), -np.sin(c.heading)], 1)
    planar = (c.velocity[:, :1] * fwd + c.velocity[:, 1:] * left) / FPS
    start = rng.uniform(-1500, 1500, size=2)
    xy = start + np.cumsum(planar, axis=0)
    z = c.pelvis + c.height_offset
    position = np.column_stack([xy, z])
    lean = c.q[:, COL["BPx"]] * 0.5
    rotation = np.column_stack([np.zeros(c.n) + rng.normal(0, 0.02), lean, c.heading])
    return position, rotation


# -- kinds -------------------------------------------------------------------------------------------


def _gait(c: _Canvas) -> None:
    p = GAIT[c.spec.kind]
    a, env, direction = c.amp, c.env, c.spec.direction
    freq = p["freq"][SPEED_INDEX[c.spec.speed]] * c.tempo
    phi = 2 * np.pi * freq * np.clip(c.tau, 0, None)
    sideways = direction in ("left", "right")
    back = -1.0 if direction == "backward" else 1.0
    lead = "L" if direction == "left" else "R"
    for side, shift in (("L", 0.0), ("R", np.pi)):
        ph = phi + shift
        swing = np.sin(ph)
        if sideways:
            # the leading leg steps out first and further, the trailing one follows it in (Hy > 0 moves
            # the left foot outwards, Hy < 0 the right one): the joint angles carry the direction
            outward = 1.0 if side == "L" else -1.0
            leading = side == lead
            step = np.clip(np.sin(phi if leading else phi - 2 * np.pi / 3), 0, None)
            c.add(f"{side}Hy", env * a * outward * (0.35 if leading else 0.12) * step)
            c.add(f"{side}Hx", env * a * -0.1 * (1 + swing) / 2)
        else:
            c.add(f"{side}Hx", env * a * -p["hip"] * swing * back * (0.7 if back < 0 else 1.0))
        c.add(f"{side}Kx", env * -(p["knee0"] + a * p["knee"] * ((1 + np.sin(ph - np.pi / 3)) / 2) ** 2))
        c.add(f"{side}Ax", env * a * p["ankle"] * np.sin(ph + np.pi / 4))
        # Hx < 0 swings a leg forward, Sx < 0 an arm: the arm swings with the opposite leg.
        c.add(f"{side}Sx", env * a * p["arm"] * swing * back * (0.3 if sideways else 1.0))
        c.add(f"{side}Ex", env * (p["elbow"] + 0.1 * a * (1 + swing) / 2))
    c.add("BTz", env * 0.08 * np.sin(phi))
    c.add("BPz", env * -0.06 * np.sin(phi))
    c.add("BTx", env * p["lean"] * back)
    speed = 1000.0 * p["stride"] * c.spec.subject.height / 1.75 * freq * env
    if sideways:
        c.velocity[:, 1] = 0.35 * speed * (1 if direction == "left" else -1)
        c.add("BTy", env * 0.07 * (-1 if direction == "left" else 1))  # BTy < 0 leans the torso to the left
    else:
        c.velocity[:, 0] = speed * back * (0.6 if back < 0 else 1.0)
    if direction == "circle":
        progress = np.cumsum(env) / max(env.sum(), 1.0)
        laps = max(1.0, round(c.action * freq / 6.0))
        sense = 1 if c.rng.random() < 0.5 else -1  # 1: counter-clockwise, turning left all the way
        c.heading = c.heading + 2 * np.pi * laps * progress * sense
        for side, sign in (("L", 1), ("R", -1)):
            inner = (side == "L") == (sense > 0)
            c.add(f"{side}Hz", env * (0.12 if inner else 0.04) * sign)
        c.add("BTy", env * -0.08 * sense)  # the body leans into the circle
    c.height_offset += env * (p["bob"] * np.cos(2 * phi) - 100.0 * p["knee0"])


def _wave(c: _Canvas) -> None:
    lift = _envelope(c.tau, c.action, ramp=0.5)
    freq = 1.0 / c.period()
    osc = np.sin(2 * np.pi * freq * np.clip(c.tau - 0.5, 0, None)) * _envelope(c.tau - 0.5, c.action - 1.0, 0.2)
    for s in c.sides():
        c.add(f"{s}Sy", lift * 1.9 * c.amp)
        c.add(f"{s}Sx", lift * -0.4)
        c.add(f"{s}Ex", lift * 1.1 + osc * 0.45 * c.amp)
        c.add(f"{s}Ez", osc * 0.5 * c.amp)
        c.add(f"{s}Wy", osc * 0.3)
    c.add("BLNz", lift * (0.15 if c.spec.side == "left" else -0.15 if c.spec.side == "right" else 0.0))


def _wipe(c: _Canvas) -> None:
    s = c.sides()[0]
    phase = 2 * np.pi * np.clip(c.tau, 0, None) / c.period()
    c.add(f"{s}Sx", c.env * -0.9)
    c.add(f"{s}Ex", c.env * 0.7)
    c.add(f"{s}Sz", c.env * 0.45 * c.amp * np.sin(phase))
    c.add(f"{s}Sy", c.env * 0.2 * c.amp * (1 + np.cos(phase)))
    c.add("BTx", c.env * 0.25)
    c.add("BTz", c.env * 0.1 * np.sin(phase) * (1 if s == "L" else -1))


def _stir(c: _Canvas) -> None:
    s = c.sides()[0]
    phase = 2 * np.pi * np.clip(c.tau, 0, None) / c.period()
    c.add(f"{s}Sx", c.env * -0.6)
    c.add(f"{s}Ex", c.env * 1.5)
    c.add(f"{s}Sz", c.env * 0.2 * c.amp * np.sin(phase))
    c.add(f"{s}Sy", c.env * 0.15 * c.amp * np.cos(phase))
    c.add(f"{s}Wx", c.env * 0.3 * c.amp * np.sin(phase + np.pi / 2))
    c.add("BTx", c.env * 0.1)


def _throw(c: _Canvas) -> None:
    s = c.sides()[0]
    windup = c.reps(lambda f: np.exp(-(((f - 0.35) / 0.15) ** 2)))
    release = c.reps(lambda f: np.exp(-(((f - 0.6) / 0.07) ** 2)))
    c.add(f"{s}Sx", (0.7 * windup - 2.1 * release) * c.amp)
    c.add(f"{s}Sy", (0.9 * windup + 0.5 * release) * c.amp)
    c.add(f"{s}Ex", 1.6 * windup + 0.2 * release)
    sign = 1 if s == "L" else -1
    c.add("BTz", sign * (0.35 * windup - 0.35 * release))
    c.add("BTx", 0.2 * release)
    c.add(f"{'R' if s == 'L' else 'L'}Sx", -0.5 * windup)


def _raise_arms(c: _Canvas) -> None:
    up = c.reps(lambda f: np.sin(np.pi * f) ** 2)
    for s in c.sides():
        c.add(f"{s}Sx", -2.6 * up * c.amp)
        c.add(f"{s}Sy", 0.3 * up)
        c.add(f"{s}Ex", 0.2 * up)
    c.add("BLNx", -0.15 * up)


def _kick(c: _Canvas) -> None:
    s = c.sides()[0]
    other = "R" if s == "L" else "L"
    chamber = c.reps(lambda f: np.exp(-(((f - 0.35) / 0.12) ** 2)))
    strike = c.reps(lambda f: np.exp(-(((f - 0.55) / 0.1) ** 2)))
    c.add(f"{s}Hx", (-0.9 * chamber - 1.3 * strike) * c.amp)
    c.add(f"{s}Kx", -1.6 * chamber - 0.1 * strike)
    c.add(f"{s}Ax", 0.3 * strike)
    c.add(f"{other}Kx", -0.2 * (chamber + strike))
    c.add("BTx", -0.15 * strike)
    for side in ("L", "R"):
        c.add(f"{side}Sy", 0.4 * (chamber + strike))


def _stomp(c: _Canvas) -> None:
    s = c.sides()[0]
    lift = c.reps(
        lambda f: np.where(f < 0.75, np.sin(np.pi * f / 0.75 * 0.5) ** 2, np.cos((f - 0.75) / 0.25 * np.pi / 2) ** 8)
    )
    c.add(f"{s}Hx", -0.8 * lift * c.amp)
    c.add(f"{s}Kx", -1.3 * lift * c.amp)
    c.add(f"{s}Ax", 0.25 * lift)
    c.add("BTx", 0.1 * lift)
    c.height_offset -= 20.0 * lift


def _squat(c: _Canvas) -> None:
    down = c.reps() * c.amp
    for s in ("L", "R"):
        c.add(f"{s}Hx", -1.4 * down)
        c.add(f"{s}Kx", -1.9 * down)
        c.add(f"{s}Ax", 0.45 * down)
        c.add(f"{s}Sx", -1.3 * down)
    c.add("BTx", 0.3 * down)
    c.height_offset -= 380.0 * down * c.spec.subject.height / 1.75


def _bow(c: _Canvas) -> None:
    down = c.reps(lambda f: np.sin(np.pi * f) ** 2) * c.amp
    c.add("BTx", 0.55 * down)
    c.add("BPx", 0.45 * down)
    c.add("BLNx", 0.3 * down)
    for s in ("L", "R"):
        c.add(f"{s}Hx", -0.3 * down)
        c.add(f"{s}Sx", -0.3 * down)
    c.height_offset -= 60.0 * down


def _jump(c: _Canvas) -> None:
    crouch = c.reps(lambda f: np.exp(-(((f - 0.25) / 0.1) ** 2)) + 0.7 * np.exp(-(((f - 0.85) / 0.08) ** 2)))
    air = c.reps(lambda f: np.clip(np.sin(np.pi * (f - 0.4) / 0.35), 0, None) * ((f > 0.4) & (f < 0.75)))
    forward = c.spec.direction == "forward"
    for s in ("L", "R"):
        c.add(f"{s}Hx", -0.9 * crouch * c.amp)
        c.add(f"{s}Kx", -1.3 * crouch * c.amp - 0.1 * air)
        c.add(f"{s}Ax", 0.4 * crouch - 0.3 * air)
        # forwards the arms swing far ahead; backwards they stay low and the torso leans back
        c.add(f"{s}Sx", 0.5 * crouch - (1.6 if forward else 0.7) * air)
    c.add("BTx", 0.2 * crouch if forward else -0.2 * air)
    c.height_offset += 280.0 * air * c.amp - 250.0 * crouch
    sign = 1.0 if forward else -0.6
    c.velocity[:, 0] = sign * 1500.0 * air


def _turn(c: _Canvas) -> None:
    size = c.turn_angle if c.turn_angle is not None else (np.pi if c.rng.random() < 0.4 else np.pi / 2)
    angle = size * (1 if c.spec.direction == "left" else -1)
    progress = np.cumsum(c.env) / max(c.env.sum(), 1.0)
    c.heading = c.heading + angle * progress
    step = np.sin(2 * np.pi * np.clip(c.tau, 0, None) / 0.9) * c.env
    sign = 1 if angle > 0 else -1
    c.add("BTz", 0.25 * sign * c.env * (1 - progress))
    c.add("BLNz", 0.3 * sign * c.env * (1 - progress))
    for s, shift in (("L", 0), ("R", np.pi)):
        c.add(f"{s}Hz", 0.25 * sign * c.env * np.sin(np.pi * progress))
        c.add(
            f"{s}Kx",
            -0.35 * np.clip(np.sin(2 * np.pi * np.clip(c.tau, 0, None) / 0.9 + shift), 0, None) * c.env,
        )
    c.add("LHx", -0.15 * step)


def _pushed(c: _Canvas) -> None:
    hit = np.exp(-(np.clip(c.tau, 0, None) / 0.35)) * (c.tau >= 0) * c.env
    back = -1.0 if c.spec.direction == "backward" else 1.0
    stumble = np.sin(2 * np.pi * np.clip(c.tau, 0, None) / 0.6) * hit
    c.add("BTx", 0.45 * back * hit)
    c.add("BPx", 0.2 * back * hit)
    c.add("BLNx", -0.3 * back * hit)
    for s, shift in (("L", 1.0), ("R", -1.0)):
        c.add(f"{s}Sy", 1.1 * hit)
        c.add(f"{s}Sx", -0.6 * back * hit)
        c.add(f"{s}Hx", -0.45 * back * shift * stumble)
        c.add(f"{s}Kx", -0.4 * hit * (1 + shift * stumble) / 2)
    c.velocity[:, 0] = back * 1200.0 * hit


DRAW: dict[str, Callable[[_Canvas], None]] = {
    "walk": _gait, "jog": _gait, "run": _gait, "wave": _wave, "wipe": _wipe, "stir": _stir,
    "throw": _throw, "raise_arms": _raise_arms, "kick": _kick, "stomp": _stomp, "squat": _squat,
    "bow": _bow, "jump": _jump, "turn": _turn, "pushed": _pushed,
}  # fmt: skip
