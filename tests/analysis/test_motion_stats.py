"""Statistics of generated vs recorded motions: exact values on small cases."""

import numpy as np
import pytest

from m2l_l2m.analysis.motion_stats import compare_by_kind, motion_statistics, moving_joints


def _sine(hz: float, seconds: float, amplitude: float = 1.0) -> np.ndarray:
    t = np.arange(int(seconds * 10)) / 10.0
    return np.stack([amplitude * np.sin(2 * np.pi * hz * t), np.zeros_like(t)], axis=1)  # [T, 2], joint 1 still


def test_statistics_of_a_sine():
    s = motion_statistics(_sine(0.5, 4.0), joints=[0])
    assert s["duration"] == 4.0
    assert s["dominant_frequency"] == pytest.approx(0.5)
    assert s["temporal_std"] == pytest.approx(np.sqrt(0.5), rel=1e-6)
    assert s["mean_abs_velocity"] == pytest.approx(np.abs(np.diff(_sine(0.5, 4.0)[:, 0])).mean())
    assert motion_statistics(np.zeros((1, 2)))["mean_abs_velocity"] == 0.0  # one frame


def test_moving_joints_and_ratios_by_kind():
    recorded = [_sine(0.5, 4.0, 2.0), _sine(0.5, 4.0, 2.0)]
    assert moving_joints(recorded, count=1) == [0]
    generated = [_sine(0.5, 4.0, 1.0), _sine(1.0, 3.0, 2.0)]
    out = compare_by_kind(generated, ["wave", "walk"], recorded, ["wave", "walk"])
    assert out["wave"]["ratio"]["temporal_std"] == pytest.approx(0.5, rel=1e-6)
    assert out["wave"]["ratio"]["duration"] == 1.0
    assert out["walk"]["ratio"]["duration"] == 0.75 and out["walk"]["ratio"]["dominant_frequency"] == pytest.approx(2.0)
    assert out["all"]["kinds_within_25pct"] == {"duration": 1.0, "mean_abs_velocity": 0.0}
    assert "run" not in compare_by_kind(generated, ["run", "run"], recorded, ["wave", "wave"])  # no recording of it
