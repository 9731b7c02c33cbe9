"""Forward kinematics of the MMM reference model: 3-D body points from the 44 KIT-ML joint angles.

Kinematic tree, joint axes and the order in which each joint's rotations apply follow the MMM
reference model file ``mmm.xml`` (as published in chahuja/language2pose ``src/skeleton/mmm.xml``):
a segment node translates from its parent, then the joint nodes below it rotate about their own
local axis in the file's order (``BPx`` then ``BPz`` then ``BPy``, and so on). The body frame is x to
the body's right, y forward, z up (the left hip sits at x = -52 mm, the front head markers at y > 0).
The root rotation is MMM's roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll) (Simox
``MathTools::rpy2eigen4f``), and the root position is in millimetres.

Lengths are fractions of the subject's height (mmm.xml is a 1 m model in mm). The limb segments are
the file's and agree with Winter's anthropometric table (thigh 0.245 H, shank 0.246 H, upper arm 0.188,
forearm 0.145, hand 0.108; hip joints at 0.530 H, ankles at 0.039 H). The file's trunk and neck offsets
add up to 0.592 H above the hips, which would put the top of the head at 1.12 H, and its clavicles
put the shoulder joints 0.39 H apart; here they are scaled to Winter's landmarks instead: shoulders at
0.818 H and 0.259 H apart, head top at 1.000 H. The stick figure is for looking at motions; it is not
the MMM converter's exact marker model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from m2l_l2m.errors import UsageError

DEFAULT_HEIGHT_M = 1.75
"""Height used when neither the MMM file nor the meta data gives one."""

_HIP_HEIGHT = 0.530
_TRUNK_SCALE = (0.818 - _HIP_HEIGHT) / (80 + 120 + 188)  # pelvis, thorax, collar segments of mmm.xml
_NECK_SCALE = (1.000 - 0.818) / (44 + 30 + 130)  # lower neck, upper neck, head segments
_SHOULDER_SCALE = (0.259 / 2) / (87 + 110)  # clavicle and shoulder segments


def _rotation(axis: str, angle: np.ndarray) -> np.ndarray:
    """[T, 3, 3] rotations about a unit axis ``x``, ``y`` or ``z`` by [T] radians."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    rows = {
        "x": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[axis]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def _fixed(rows: Sequence[Sequence[float]]) -> np.ndarray:
    return np.asarray(rows, dtype=np.float64)


@dataclass(frozen=True)
class Point:
    """One point of the stick figure.

    :ivar name: e.g. ``"left_knee"``.
    :ivar parent: the point it hangs from (None for the pelvis).
    :ivar offset: translation from the parent in the parent's rotated frame, in units of body height.
    :ivar joints: short names of the KIT-ML joints that rotate at this point, in the order applied.
    :ivar fixed: a constant rotation applied before the joints (the foot's tilted axes), or None.
    """

    name: str
    parent: str | None
    offset: tuple[float, float, float]
    joints: tuple[str, ...] = ()
    fixed: np.ndarray | None = None


# the constant rotations of mmm.xml's LMrot_joint / LFx_joint (RMrot_joint / RFx_joint) transforms
_FOOT_FRAMES = {
    "left": (
        _fixed([[0.987688, 0.151104, -0.0404882], [-0.156434, 0.954034, -0.255633], [0, 0.258819, 0.965926]]),
        _fixed([[0.987688, -0.151104, -0.0404882], [0.156434, 0.954034, 0.255633], [0, -0.258819, 0.965926]]),
    ),
    "right": (
        _fixed([[0.987688, -0.151104, 0.0404882], [0.156434, 0.954034, -0.255633], [0, 0.258819, 0.965926]]),
        _fixed([[0.987688, 0.151104, 0.0404882], [-0.156434, 0.954034, 0.255633], [0, -0.258819, 0.965926]]),
    ),
}


def _side(prefix: str, sign: float) -> list[Point]:
    """The arm and leg of one side; ``sign`` is -1 for the left (MMM's -x), +1 for the right."""
    side = "left" if sign < 0 else "right"
    p = prefix
    mid, toe = _FOOT_FRAMES[side]
    s = _SHOULDER_SCALE
    return [
        Point(f"{side}_clavicle", "neck", (sign * 87 * s, 0, 0)),
        Point(f"{side}_shoulder", f"{side}_clavicle", (sign * 110 * s, 0, 0), (f"{p}Sx", f"{p}Sz", f"{p}Sy")),
        Point(f"{side}_elbow", f"{side}_shoulder", (0, 0, -0.188), (f"{p}Ex", f"{p}Ez")),
        Point(f"{side}_wrist", f"{side}_elbow", (0, 0, -0.145), (f"{p}Wx", f"{p}Wy")),
        Point(f"{side}_hand", f"{side}_wrist", (0, 0, -0.108)),
        Point(f"{side}_hip", "pelvis", (sign * 0.052, 0, 0), (f"{p}Hx", f"{p}Hz", f"{p}Hy")),
        Point(f"{side}_knee", f"{side}_hip", (0, 0, -0.245), (f"{p}Kx",)),
        Point(f"{side}_ankle", f"{side}_knee", (0, 0, -0.246), (f"{p}Ax", f"{p}Az", f"{p}Ay")),
        # the heel marker's x, y, at sole level (the ankle is 0.039 H above the floor)
        Point(f"{side}_heel", f"{side}_ankle", (0.0005 * -sign, -0.0333, -0.0390)),
        Point(f"{side}_midfoot", f"{side}_ankle", (0.0006, 0.0238, -0.0187), (f"{p}Mrot",), mid),
        Point(f"{side}_toe", f"{side}_midfoot", (0.0088 * sign, 0.0537, -0.0144), (f"{p}Fx",), toe),
        Point(f"{side}_toe_tip", f"{side}_toe", (0.0142 * -sign, 0.0337, -0.0024)),
    ]


POINTS: tuple[Point, ...] = (
    Point("pelvis", None, (0, 0, 0)),
    Point("abdomen", "pelvis", (0, 0, 80 * _TRUNK_SCALE), ("BPx", "BPz", "BPy")),
    Point("chest", "abdomen", (0, 0, 120 * _TRUNK_SCALE), ("BTx", "BTz", "BTy")),
    Point("neck", "chest", (0, 0, 188 * _TRUNK_SCALE)),
    Point("lower_neck", "neck", (0, 0, 44 * _NECK_SCALE), ("BLNx", "BLNz", "BLNy")),
    Point("upper_neck", "lower_neck", (0, 0, 30 * _NECK_SCALE), ("BUNx", "BUNz", "BUNy")),
    Point("head_top", "upper_neck", (0, 0, 130 * _NECK_SCALE)),
    *_side("L", -1.0),
    *_side("R", 1.0),
)
"""Points in tree order (every parent before its children)."""

POINT_NAMES: tuple[str, ...] = tuple(p.name for p in POINTS)
POINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(POINT_NAMES)}
BONES: tuple[tuple[int, int], ...] = tuple((POINT_INDEX[p.parent], POINT_INDEX[p.name]) for p in POINTS if p.parent)
"""(parent, child) point indices of the lines to draw."""
FOOT_POINTS: tuple[int, ...] = tuple(
    POINT_INDEX[f"{s}_{n}"] for s in ("left", "right") for n in ("ankle", "heel", "midfoot", "toe", "toe_tip")
)


def euler_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """[T, 3] roll, pitch, yaw (radians) -> [T, 3, 3] rotations Rz(yaw) Ry(pitch) Rx(roll)."""
    rpy = np.asarray(rpy, dtype=np.float64)
    return _rotation("z", rpy[:, 2]) @ _rotation("y", rpy[:, 1]) @ _rotation("x", rpy[:, 0])


def forward_kinematics(
    joint_angles: np.ndarray,
    joint_names: Sequence[str],
    root_position: np.ndarray | None = None,
    root_rotation: np.ndarray | None = None,
    height: float | None = None,
) -> np.ndarray:
    """World positions of the stick figure's points.

    :param joint_angles: [T, J] radians, columns named by ``joint_names`` (full ``"LKx_joint"`` or
        short ``"LKx"`` names; joints the model has but the motion lacks stay at 0).
    :param root_position: [T, 3] millimetres; None puts the pelvis at (0, 0, 0.53 H) in every frame,
        so the figure stands on the floor in place.
    :param root_rotation: [T, 3] roll, pitch, yaw in radians; None faces +y.
    :param height: the subject's height in metres (:data:`DEFAULT_HEIGHT_M` when None).
    :return: [T, P, 3] float64 metres, points in :data:`POINT_NAMES` order, z up.
    """
    return forward_kinematics_frames(joint_angles, joint_names, root_position, root_rotation, height)[0]


def forward_kinematics_frames(
    joint_angles: np.ndarray,
    joint_names: Sequence[str],
    root_position: np.ndarray | None = None,
    root_rotation: np.ndarray | None = None,
    height: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`forward_kinematics`, and each point's frame: ([T, P, 3] metres, [T, P, 3, 3] world
    rotations after the point's own joints have turned; identity everywhere at zero angles)."""
    angles = np.asarray(joint_angles, dtype=np.float64)
    if angles.ndim != 2 or angles.shape[1] != len(joint_names):
        raise ValueError(f"joint_angles must be [T, {len(joint_names)}], got {list(angles.shape)}")
    frames = angles.shape[0]
    h = float(height) if height else DEFAULT_HEIGHT_M
    if not np.isfinite(h) or h <= 0:
        raise UsageError(f"height must be a positive number of metres, got {height!r}")
    column = {name.removesuffix("_joint"): i for i, name in enumerate(joint_names)}
    zeros = np.zeros(frames)
    if root_position is None:
        origin = np.tile([0.0, 0.0, _HIP_HEIGHT * h], (frames, 1))
    else:
        origin = np.asarray(root_position, dtype=np.float64).reshape(frames, 3) / 1000.0
    rotation = np.tile(np.eye(3), (frames, 1, 1)) if root_rotation is None else euler_to_matrix(root_rotation)
    positions = np.zeros((frames, len(POINTS), 3))
    frames_rot: list[np.ndarray] = []
    for i, point in enumerate(POINTS):
        if point.parent is None:
            pos, rot = origin, rotation
        else:
            j = POINT_INDEX[point.parent]
            pos = positions[:, j] + np.einsum("tij,j->ti", frames_rot[j], np.asarray(point.offset) * h)
            rot = frames_rot[j]
        if point.fixed is not None:
            rot = rot @ point.fixed
        for joint in point.joints:
            axis = "y" if joint.endswith("Mrot") else joint[-1]
            value = angles[:, column[joint]] if joint in column else zeros
            rot = rot @ _rotation(axis, value)
        positions[:, i] = pos
        frames_rot.append(rot)
    return positions, np.stack(frames_rot, axis=1)
