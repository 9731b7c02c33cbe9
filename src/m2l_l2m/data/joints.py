"""The 44 MMM joints of the KIT Motion-Language Dataset and their limits.

Names and order are those of the release files (``../shared/docs/kitml-format.md``). Limits are the
MMM reference model's where the format notes give them (``LKx``/``RKx`` knee, ``LEx``/``REx`` elbow,
``LMrot``/``RMrot``); the others are conservative anatomical ranges used by the synthetic generator
to keep its poses plausible. They are not used to reject real data.
"""

from __future__ import annotations

JOINT_SUFFIX = "_joint"

KITML_JOINTS_SHORT: tuple[str, ...] = (
    "BLNx", "BLNy", "BLNz", "BPx", "BPy", "BPz", "BTx", "BTy", "BTz", "BUNx", "BUNy", "BUNz",
    "LAx", "LAy", "LAz", "LEx", "LEz", "LHx", "LHy", "LHz", "LKx", "LSx", "LSy", "LSz", "LWx", "LWy",
    "LFx", "LMrot",
    "RAx", "RAy", "RAz", "REx", "REz", "RHx", "RHy", "RHz", "RKx", "RSx", "RSy", "RSz", "RWx", "RWy",
    "RFx", "RMrot",
)  # fmt: skip
"""The 44 joints in release order, without the ``_joint`` suffix."""

KITML_JOINTS: tuple[str, ...] = tuple(name + JOINT_SUFFIX for name in KITML_JOINTS_SHORT)
"""The 44 joint names exactly as they appear in ``<JointOrder>``."""

NUM_JOINTS = len(KITML_JOINTS)

_SIDE_LIMITS: dict[str, tuple[float, float]] = {
    "Ax": (-0.8, 0.8), "Ay": (-0.5, 0.5), "Az": (-0.5, 0.5),
    "Ex": (0.0, 2.793), "Ez": (-1.5, 1.5),
    "Hx": (-2.0, 0.8), "Hy": (-0.8, 0.8), "Hz": (-0.8, 0.8),
    "Kx": (-2.269, 0.0),
    "Sx": (-3.0, 1.0), "Sy": (-1.0, 3.0), "Sz": (-1.5, 1.5),
    "Wx": (-1.2, 1.2), "Wy": (-0.8, 0.8),
    "Fx": (-0.6, 0.6), "Mrot": (-0.262, 0.262),
}  # fmt: skip
_BODY_LIMITS: dict[str, tuple[float, float]] = {
    "BLNx": (-0.6, 0.6), "BLNy": (-0.6, 0.6), "BLNz": (-0.8, 0.8),
    "BPx": (-0.8, 0.8), "BPy": (-0.6, 0.6), "BPz": (-0.6, 0.6),
    "BTx": (-0.6, 0.6), "BTy": (-0.5, 0.5), "BTz": (-0.6, 0.6),
    "BUNx": (-0.6, 0.6), "BUNy": (-0.6, 0.6), "BUNz": (-0.8, 0.8),
}  # fmt: skip


def joint_limits(short_name: str) -> tuple[float, float]:
    """Lower and upper limit in radians of a joint given by its short name (``"LKx"``)."""
    if short_name in _BODY_LIMITS:
        return _BODY_LIMITS[short_name]
    if short_name[0] in "LR" and short_name[1:] in _SIDE_LIMITS:
        return _SIDE_LIMITS[short_name[1:]]
    raise KeyError(f"unknown joint {short_name!r}")


JOINT_LIMITS: tuple[tuple[float, float], ...] = tuple(joint_limits(n) for n in KITML_JOINTS_SHORT)
"""(lower, upper) per joint, in ``KITML_JOINTS`` order."""
