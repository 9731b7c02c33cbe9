"""How well a motion comes back from its tokens: errors in z units, degrees per joint group,
forward-kinematics positions (mm) and the root trajectory (mm)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from m2l_l2m.data.kinematics import forward_kinematics
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout, integrate_root

JOINT_GROUPS: dict[str, tuple[str, ...]] = {
    "torso and head": ("BLN", "BP", "BT", "BUN"),
    "left arm": ("LS", "LE", "LW"),
    "right arm": ("RS", "RE", "RW"),
    "left leg": ("LH", "LK", "LA", "LF", "LM"),
    "right leg": ("RH", "RK", "RA", "RF", "RM"),
}
"""Joint groups by the prefix of the MMM joint name (``LKx_joint`` is the left leg's)."""


def joint_group(name: str) -> str:
    """The group of a joint name (``"other"`` for one no group claims)."""
    short = name.removesuffix("_joint")
    for group, prefixes in JOINT_GROUPS.items():
        if any(short.startswith(p) and short[len(p) :] in ("x", "y", "z", "rot") for p in prefixes):
            return group
    return "other"


@dataclass
class ReconstructionErrors:
    """Sums of squared and absolute errors over many motions; :meth:`summary` gives the means."""

    layout: MotionLayout
    z_squared: float = 0.0
    z_values: int = 0
    degrees_squared: dict[str, float] = field(default_factory=dict)
    degrees_values: dict[str, int] = field(default_factory=dict)
    position_mm: float = 0.0
    position_points: int = 0
    root_mm: float = 0.0
    root_frames: int = 0
    root_end_mm: list[float] = field(default_factory=list)

    def add(self, original: np.ndarray, rebuilt: np.ndarray, norm: NormStats) -> None:
        """One motion: z-scored features [T, F] (no flag) and their reconstruction [T, F]."""
        if original.shape != rebuilt.shape:
            raise ValueError(f"a motion and its reconstruction differ in shape: {original.shape} vs {rebuilt.shape}")
        difference = rebuilt - original
        self.z_squared += float((difference**2).sum())
        self.z_values += difference.size
        physical_original, physical_rebuilt = norm.denormalize(original), norm.denormalize(rebuilt)
        joints = self.layout.joints
        degrees = np.degrees(self.layout.joint_part(physical_rebuilt) - self.layout.joint_part(physical_original))
        for j, name in enumerate(joints):
            group = joint_group(name)
            self.degrees_squared[group] = self.degrees_squared.get(group, 0.0) + float((degrees[:, j] ** 2).sum())
            self.degrees_values[group] = self.degrees_values.get(group, 0) + degrees.shape[0]
        # the pose alone (root at the origin, facing +y): what the joint angles put where
        a = forward_kinematics(self.layout.joint_part(physical_original), joints)
        b = forward_kinematics(self.layout.joint_part(physical_rebuilt), joints)
        self.position_mm += float(np.linalg.norm(a - b, axis=-1).sum() * 1000.0)
        self.position_points += a.shape[0] * a.shape[1]
        root_a, root_b = self.layout.root_part(physical_original), self.layout.root_part(physical_rebuilt)
        if root_a is not None:
            path_a, path_b = integrate_root(root_a, 10.0)[0], integrate_root(root_b, 10.0)[0]
            gap = np.linalg.norm(path_a - path_b, axis=-1)
            self.root_mm += float(gap.sum())
            self.root_frames += gap.shape[0]
            self.root_end_mm.append(float(gap[-1]))

    def summary(self) -> dict[str, float | dict[str, float] | None]:
        """Root mean squares (z units; degrees per group), mean point error (mm), mean root-path gap
        and mean gap at the end of the motion (mm; None without a root block)."""
        rms = lambda s, n: float(np.sqrt(s / n)) if n else float("nan")  # noqa: E731
        return {
            "rmse_z": rms(self.z_squared, self.z_values),
            "rmse_degrees": {g: rms(self.degrees_squared[g], self.degrees_values[g]) for g in self.degrees_squared},
            "position_error_mm": self.position_mm / self.position_points if self.position_points else float("nan"),
            "root_path_error_mm": self.root_mm / self.root_frames if self.root_frames else None,
            "root_end_error_mm": float(np.mean(self.root_end_mm)) if self.root_end_mm else None,
        }


def reconstruction_summary(
    originals: Sequence[np.ndarray], rebuilt: Sequence[np.ndarray], layout: MotionLayout, norm: NormStats
) -> dict[str, float | dict[str, float] | None]:
    """:meth:`ReconstructionErrors.summary` over pairs of z-scored motions [T_i, F]."""
    errors = ReconstructionErrors(layout)
    for a, b in zip(originals, rebuilt, strict=True):
        errors.add(a, b, norm)
    return errors.summary()
