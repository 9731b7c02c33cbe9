"""The optional root-motion block of input features (``data.root_features``): how the body
travels and turns, which the paper's 44 joint angles do not say (a sidestep to the left and one to
the right can have the same joint angles; only the root moves).

Per frame: the root's velocity in the body's own frame (forward, to the left, up; m/s) and its yaw
rate (rad/s), from the MMM root position (mm) and rotation (roll, pitch, yaw in rad). Each is a
centred difference over :data:`WINDOW_S` seconds, so that a 10 Hz sample stands for the motion over
its own tenth of a second rather than the jitter of one 100 Hz frame. Velocities, not positions: they
do not depend on where in the room a motion was recorded, and a generated motion's trajectory is
their integral (:func:`integrate_root`).

The MMM body frame has x to the body's right and y forward; a root with yaw h faces (-sin h, cos h)
and its left is (-cos h, -sin h) (as the synthetic generator and the stick-figure renderer use it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.mmm import MMMMotion

ROOT_FEATURES: tuple[str, ...] = ("root_forward_velocity", "root_left_velocity", "root_up_velocity", "root_yaw_rate")
"""Names of the root block's columns, in order: m/s, m/s, m/s, rad/s."""
WINDOW_S = 0.1
"""Seconds over which each velocity is a centred difference (one 10 Hz step)."""
STANDING_PELVIS_MM = 927.5
"""Where an exported generated motion's root starts: the pelvis of a 1.75 m subject (0.53 H)."""


def _heading_axes(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[T, 2] forward and [T, 2] left unit vectors in the floor plane of a root with yaw [T]."""
    forward = np.stack([-np.sin(yaw), np.cos(yaw)], 1)
    left = np.stack([-np.cos(yaw), -np.sin(yaw)], 1)
    return forward, left


def centred_rate(values: np.ndarray, rate: float, window_s: float = WINDOW_S) -> np.ndarray:
    """[T, ...] -> [T, ...] change per second, (x[t + h] - x[t - h]) / (2h / rate) with h half the
    window in frames (at least 1) and the indices clamped at both ends; zeros for one frame."""
    frames = values.shape[0]
    if frames < 2:
        return np.zeros_like(values, dtype=np.float64)
    half = max(1, int(round(window_s * rate / 2)))
    t = np.arange(frames)
    ahead, behind = np.minimum(t + half, frames - 1), np.maximum(t - half, 0)
    span = ((ahead - behind) / rate).reshape(-1, *([1] * (values.ndim - 1)))
    return (values[ahead] - values[behind]) / span


def root_velocity_features(
    motion: MMMMotion, source: str = "", where: str = "MotionFrames", window_s: float = WINDOW_S
) -> np.ndarray:
    """[T, 4] float32 :data:`ROOT_FEATURES` of every frame of a motion.

    :raises DataFormatError: naming ``source`` and ``where`` when the motion has no root position or rotation.
    """
    if motion.root_position is None or motion.root_rotation is None:
        lacking = " and ".join(n for n, v in (("<RootPosition>", motion.root_position),
                                              ("<RootRotation>", motion.root_rotation)) if v is None)  # fmt: skip
        raise DataFormatError(source, where, f"has no {lacking}, which data.root_features=true reads")
    rate = motion.frame_rate
    position_m = np.asarray(motion.root_position, dtype=np.float64) / 1000.0
    yaw = np.unwrap(np.asarray(motion.root_rotation, dtype=np.float64)[:, 2])
    velocity = centred_rate(position_m, rate, window_s)
    forward, left = _heading_axes(yaw)
    planar = velocity[:, :2]
    features = np.column_stack([
        (planar * forward).sum(1), (planar * left).sum(1), velocity[:, 2], centred_rate(yaw, rate, window_s),
    ])  # fmt: skip
    return features.astype(np.float32)


def integrate_root(
    features: np.ndarray, rate: float, start_height_mm: float = STANDING_PELVIS_MM
) -> tuple[np.ndarray, np.ndarray]:
    """A root trajectory from [T, 4] :data:`ROOT_FEATURES` at ``rate`` Hz: position [T, 3] mm and
    rotation [T, 3] rad (roll and pitch 0), starting at (0, 0, ``start_height_mm``) facing +y.

    Frame t moves by frame t's velocity for 1/rate s, in the heading halfway through that step (the
    midpoint rule: exact for a constant velocity and yaw rate to second order).
    """
    f = np.asarray(features, dtype=np.float64)
    if f.ndim != 2 or f.shape[1] != len(ROOT_FEATURES):
        raise ValueError(f"root features must be [T, {len(ROOT_FEATURES)}], got {list(f.shape)}")
    dt = 1.0 / rate
    yaw = np.concatenate([[0.0], np.cumsum(f[:-1, 3] * dt)])
    forward, left = _heading_axes(yaw + 0.5 * dt * f[:, 3])
    step_mm = 1000.0 * dt * (f[:, :1] * forward + f[:, 1:2] * left)
    planar = np.concatenate([np.zeros((1, 2)), np.cumsum(step_mm[:-1], 0)])
    height = start_height_mm + np.concatenate([[0.0], np.cumsum(1000.0 * dt * f[:-1, 2])])
    position = np.column_stack([planar, height])
    rotation = np.column_stack([np.zeros_like(yaw), np.zeros_like(yaw), yaw])
    return position, rotation


@dataclass(frozen=True)
class MotionLayout:
    """The columns of a model's motion features (before the active flag): the joints' angles, then
    the root block when the model was trained with ``data.root_features=true``.

    :ivar joints: J joint names.
    :ivar root: () or :data:`ROOT_FEATURES`.
    """

    joints: tuple[str, ...]
    root: tuple[str, ...] = ()

    @classmethod
    def of(cls, data_state: Mapping[str, Any]) -> MotionLayout:
        """From a checkpoint's data state (which lacks ``root_features`` when it predates them)."""
        return cls(tuple(data_state["joints"]), tuple(data_state.get("root_features") or ()))

    @property
    def names(self) -> tuple[str, ...]:
        return (*self.joints, *self.root)

    @property
    def width(self) -> int:
        """F: joints plus root columns."""
        return len(self.joints) + len(self.root)

    @property
    def has_root(self) -> bool:
        return bool(self.root)

    def joint_part(self, features: np.ndarray) -> np.ndarray:
        """[..., F] -> [..., J], the joint angles."""
        return features[..., : len(self.joints)]

    def root_part(self, features: np.ndarray) -> np.ndarray | None:
        """[..., F] -> [..., 4], the root block, or None without one."""
        return features[..., len(self.joints) : self.width] if self.root else None


def motion_columns(
    motion: MMMMotion, joints: Sequence[str], root: bool, source: str = "", where: str = "MotionFrames"
) -> np.ndarray:
    """[T, F] float32 of every frame: the named joints' angles, then (``root``) the root block.

    :raises DataFormatError: naming ``source`` and ``where`` when ``root`` and the motion has no root
        trajectory.
    """
    angles = motion.select_joints(joints)
    if not root:
        return angles
    return np.concatenate([angles, root_velocity_features(motion, source, where)], axis=1)
