"""The jerk at step boundaries on exact small cases."""

import numpy as np

from m2l_l2m.metrics.transitions import boundaries, jerk, transition_jerk


def test_the_jerk_of_a_cubic_is_constant_and_of_a_step_peaks_at_it():
    t = np.arange(20, dtype=np.float64) / 10
    cubic = np.stack([t**3, -(t**3)], 1)  # third derivative 6 and -6
    np.testing.assert_allclose(jerk(cubic)[1:18], 6.0, atol=1e-6)
    assert jerk(cubic)[0] == 0.0 and jerk(np.zeros((3, 2))).tolist() == [0.0, 0.0, 0.0]
    step = np.zeros((20, 1))
    step[10:] = 1.0  # a jump of one unit between frames 9 and 10
    curve = jerk(step)
    assert curve.argmax() == 9 and curve.max() == 2 * 1000.0  # third differences 1, -2, 1 (x 10^3) at 8, 9, 10


def test_transition_jerk_over_windows_around_each_boundary():
    step = np.zeros((40, 1))
    step[10:] = 1.0
    step[30:] = 0.0
    result = transition_jerk(step, boundaries([10, 20, 10]), half_window=3)
    assert result["n"] == 2 and result["peak"] == 2000.0
    assert np.isclose(result["area"], (1 + 2 + 1) * 1000.0 / 10)  # the window's jerk times 0.1 s
    smooth = np.sin(np.arange(40) / 10)[:, None]
    assert transition_jerk(smooth, [10, 30])["peak"] < 2.0
    assert transition_jerk(step, []) == {"peak": None, "area": None, "n": 0}
