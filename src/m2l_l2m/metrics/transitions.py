"""How smoothly a motion passes from one step to the next: the jerk at its step boundaries, FlowMDM's
peak jerk and area under the jerk (Barquero et al. 2024), on the z-scored 10 Hz frames, so that a
generated motion is compared with the recordings in the same units."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RATE_HZ = 10.0


def jerk(motion: np.ndarray, rate: float = RATE_HZ) -> np.ndarray:
    """[T, F] frames -> [T] the mean absolute third derivative over the features (units per s^3), at
    the frame each third difference centres on (zero where there is none)."""
    x = np.asarray(motion, dtype=np.float64)
    out = np.zeros(len(x))
    if len(x) >= 4:
        third = np.abs(np.diff(x, n=3, axis=0)).mean(1) * rate**3
        out[1 : 1 + len(third)] = third
    return out


def boundaries(step_lengths: Sequence[int]) -> list[int]:
    """The frames where each step after the first starts, from the steps' lengths in frames."""
    return [int(b) for b in np.cumsum(step_lengths)[:-1]]


def transition_jerk(motion: np.ndarray, at: Sequence[int], half_window: int = 5,
                    rate: float = RATE_HZ) -> dict[str, float | int | None]:  # fmt: skip
    """Over the windows of ``half_window`` frames either side of each boundary frame in ``at``: the
    mean of each window's peak jerk (``peak``) and of its area under the jerk (``area``, units per
    s^2), and the boundaries counted (``n``; None figures without any)."""
    curve = jerk(motion, rate)
    peaks, areas = [], []
    for b in at:
        window = curve[max(0, b - half_window) : b + half_window + 1]
        if len(window):
            peaks.append(float(window.max()))
            areas.append(float(window.sum() / rate))
    if not peaks:
        return {"peak": None, "area": None, "n": 0}
    return {"peak": float(np.mean(peaks)), "area": float(np.mean(areas)), "n": len(peaks)}
