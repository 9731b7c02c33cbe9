"""The motion feature vector of Guo et al. (CVPR 2022, ``motion_process.py`` of their text-to-motion
repository), as KIT-ML and HumanML3D are shared in the HumanML3D layout.

Coordinates are y up; after :func:`canonical_positions` the body stands on the floor (lowest point
at y = 0), its pelvis starts above the origin and it faces +z in the first frame (x is its left).
For J joints a frame of T - 1 holds ``12 J - 1`` numbers (251 for KIT-ML's 21 joints):

==================  ===========  =====================================================================
block               width        content
==================  ===========  =====================================================================
root_rot_vel        1            half the change of the heading angle to the next frame (radians)
root_lin_vel        2            the pelvis's x and z step to the next frame, in the heading frame
root_y              1            the pelvis's height
ric                 3 (J - 1)    every other joint relative to the pelvis's floor point, heading frame
rot                 6 (J - 1)    every other joint's rotation relative to its parent: the matrix's
                                 first two columns (the continuous 6-D form)
local_vel           3 J          every joint's step to the next frame, in the heading frame
foot_contact        4            left then right foot: 1 where the foot point moves slower than the
                                 threshold
==================  ===========  =====================================================================

:func:`recover_from_ric` integrates the root and gives back the joint positions (Guo's function
of that name): it is how a test checks that the blocks agree with each other.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

UP = np.array([0.0, 1.0, 0.0])


KIT_CONTACT_STEP = 0.05
"""Guo et al.'s KIT-ML threshold on a foot point's squared step per frame (``process_file(source_data,
0.05)`` in their ``motion_process.py``), in the units of the positions: on millimetres almost only a
foot that does not move at all."""


def speed_of_step(squared_step: float, frame_rate: float) -> float:
    """A threshold on the squared step per frame as a speed (units per second)."""
    return float(np.sqrt(squared_step) * frame_rate)


@dataclass(frozen=True)
class Skeleton:
    """A joint set in Guo's layout.

    :ivar names: J joint names, the pelvis first.
    :ivar parents: J parent indices (-1 for the pelvis), every parent before its children.
    :ivar face: (right hip, left hip, right shoulder, left shoulder), for the heading.
    :ivar feet: ((left foot points), (right foot points)), for the contacts.
    :ivar frame_rate: frames per second of the layout's files.
    :ivar contact_speed: a foot point slower than this (units per second) touches the floor.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    face: tuple[int, int, int, int]
    feet: tuple[tuple[int, int], tuple[int, int]]
    frame_rate: float
    contact_speed: float

    @property
    def joints(self) -> int:
        return len(self.names)

    @property
    def width(self) -> int:
        return feature_width(self.joints)


KIT_SKELETON = Skeleton(
    names=("pelvis", "abdomen", "chest", "neck", "head", "right_shoulder", "right_elbow", "right_wrist",
           "left_shoulder", "left_elbow", "left_wrist", "right_hip", "right_knee", "right_ankle",
           "right_midfoot", "right_toe", "left_hip", "left_knee", "left_ankle", "left_midfoot", "left_toe"),
    parents=(-1, 0, 1, 2, 3, 3, 5, 6, 3, 8, 9, 0, 11, 12, 13, 14, 0, 16, 17, 18, 19),
    face=(11, 16, 5, 8),
    feet=((19, 20), (14, 15)),
    frame_rate=12.5,
    contact_speed=speed_of_step(KIT_CONTACT_STEP, 12.5),
)  # fmt: skip
"""KIT-ML's 21 joints in Guo's order (``paramUtil.kit_kinematic_chain``), 12.5 Hz, in the published
KIT-ML units: millimetres of the MMM reference body (1 m tall), contacts where a foot point's
squared step is below :data:`KIT_CONTACT_STEP` (docs/data.md, "Units of the export")."""

KIT_PHYSICAL_SKELETON = replace(KIT_SKELETON, contact_speed=894.4)
"""The same joints in physical units: millimetres of the recorded body, contacts below 0.894 m/s
(HumanML3D's threshold, 0.002 m^2 per frame at 20 Hz, as a speed)."""


def feature_width(joints: int) -> int:
    """D = 4 + 3 (J - 1) + 6 (J - 1) + 3 J + 4 = 12 J - 1."""
    return 12 * joints - 1


def joints_of_width(width: int) -> int | None:
    """J for a feature width D in Guo's layout, or None when D is not 12 J - 1."""
    return (width + 1) // 12 if width > 11 and (width + 1) % 12 == 0 else None


def feature_names(width: int) -> tuple[str, ...]:
    """Column names: Guo's blocks for a width of 12 J - 1 (``ric_3_x``, ``rot_3_0``, ``vel_0_y``, ...),
    ``f000``, ``f001``, ... for any other width."""
    joints = joints_of_width(width)
    if joints is None:
        return tuple(f"f{i:03d}" for i in range(width))
    axes = ("x", "y", "z")
    names = ["root_rot_vel", "root_vel_x", "root_vel_z", "root_y"]
    names += [f"ric_{j}_{a}" for j in range(1, joints) for a in axes]
    names += [f"rot_{j}_{k}" for j in range(1, joints) for k in range(6)]
    names += [f"vel_{j}_{a}" for j in range(joints) for a in axes]
    names += ["contact_left_0", "contact_left_1", "contact_right_0", "contact_right_1"]
    return tuple(names)


def _yaw_matrix(angle: np.ndarray) -> np.ndarray:
    """[T] -> [T, 3, 3] rotations about +y (z+ goes to (sin a, 0, cos a))."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((*np.shape(angle), 3, 3))
    out[..., 0, 0], out[..., 0, 2], out[..., 1, 1], out[..., 2, 0], out[..., 2, 2] = c, s, 1.0, -s, c
    return out


def heading(positions: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """[T, J, 3] -> [T] the body's heading angle: R_y(angle) turns +z into its forward direction
    (up x (hip and shoulder lines from left to right), as Guo's ``inverse_kinematics_np``)."""
    r_hip, l_hip, r_sdr, l_sdr = skeleton.face
    across = (positions[:, r_hip] - positions[:, l_hip]) + (positions[:, r_sdr] - positions[:, l_sdr])
    forward = np.cross(UP, across)
    return np.arctan2(forward[:, 0], forward[:, 2])


def canonical_positions(positions: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """[T, J, 3] y-up positions -> the same motion on the floor, starting above the origin, facing +z."""
    out = np.asarray(positions, dtype=np.float64).copy()
    out[..., 1] -= out[..., 1].min()
    out[..., [0, 2]] -= out[0, 0, [0, 2]]
    turn = _yaw_matrix(-heading(out[:1], skeleton))[0]
    return out @ turn.T


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def motion_features(positions: np.ndarray, rotations: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """Guo's feature vector of a canonical motion.

    :param positions: [T, J, 3] from :func:`canonical_positions` (T >= 2).
    :param rotations: [T, J, 3, 3] each joint's world rotation in the same axes; only each joint's
        rotation relative to its parent is used.
    :return: [T - 1, 12 J - 1] float32.
    """
    frames, joints = positions.shape[:2]
    if frames < 2:
        raise ValueError(f"a motion needs at least 2 frames for its features, got {frames}")
    if joints != skeleton.joints or rotations.shape != (frames, joints, 3, 3):
        raise ValueError(f"expected [T, {skeleton.joints}, 3] positions and [T, {skeleton.joints}, 3, 3] "
                         f"rotations, got {list(positions.shape)} and {list(rotations.shape)}")  # fmt: skip
    to_local = _yaw_matrix(-heading(positions, skeleton))  # world -> heading frame, Guo's r_rot
    root = positions[:, 0]
    step = root[1:] - root[:-1]
    root_lin_vel = np.einsum("tij,tj->ti", to_local[1:], step)[:, [0, 2]]
    angle = -heading(positions, skeleton)
    root_rot_vel = _wrap(angle[1:] - angle[:-1]) / 2.0
    floor_relative = positions.copy()
    floor_relative[..., [0, 2]] -= root[:, None, [0, 2]]
    ric = np.einsum("tij,tkj->tki", to_local, floor_relative)[:, 1:].reshape(frames, -1)
    parents = np.asarray(skeleton.parents[1:])
    local = np.einsum("tkji,tkjl->tkil", rotations[:, parents], rotations[:, 1:])
    rot6 = np.concatenate([local[..., :, 0], local[..., :, 1]], axis=-1).reshape(frames, -1)
    local_vel = np.einsum("tij,tkj->tki", to_local[:-1], positions[1:] - positions[:-1]).reshape(frames - 1, -1)
    limit = (skeleton.contact_speed / skeleton.frame_rate) ** 2
    contacts = [
        (np.sum((positions[1:, list(side)] - positions[:-1, list(side)]) ** 2, axis=-1) < limit).astype(np.float64)
        for side in skeleton.feet
    ]
    blocks = [root_rot_vel[:, None], root_lin_vel, root[:-1, 1:2], ric[:-1], rot6[:-1], local_vel, *contacts]
    return np.concatenate(blocks, axis=1).astype(np.float32)


def recover_from_ric(features: np.ndarray, joints: int) -> np.ndarray:
    """[T, 12 J - 1] -> [T, J, 3] joint positions, the root integrated from its velocities (Guo's
    ``recover_from_ric``: the first frame faces +z above the origin)."""
    features = np.asarray(features, dtype=np.float64)
    if features.ndim != 2 or features.shape[1] != feature_width(joints):
        raise ValueError(f"expected [T, {feature_width(joints)}] features, got {list(features.shape)}")
    frames = features.shape[0]
    angle = np.concatenate([[0.0], np.cumsum(2.0 * features[:-1, 0])])
    to_world = _yaw_matrix(-angle)
    steps = np.zeros((frames, 3))
    steps[1:, [0, 2]] = features[:-1, 1:3]
    root = np.cumsum(np.einsum("tij,tj->ti", to_world, steps), axis=0)
    root[:, 1] = features[:, 3]
    local = features[:, 4 : 4 + 3 * (joints - 1)].reshape(frames, joints - 1, 3)
    others = np.einsum("tij,tkj->tki", to_world, local)
    others[..., [0, 2]] += root[:, None, [0, 2]]
    return np.concatenate([root[:, None], others], axis=1)


def group_std(std: np.ndarray, joints: int) -> np.ndarray:
    """Guo's ``mean_variance``: each block's standard deviations replaced by their mean (the root
    blocks one by one, then ric, rot, local_vel and the contacts), so that no single column is
    blown up by z-scoring."""
    out = np.asarray(std, dtype=np.float64).copy()
    edges = [0, 1, 3, 4, 4 + 3 * (joints - 1), 4 + 9 * (joints - 1), 4 + 9 * (joints - 1) + 3 * joints, len(out)]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        out[a:b] = out[a:b].mean()
    return out.astype(np.float32)
