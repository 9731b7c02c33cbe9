"""Statistics of generated vs recorded motions: exact values on small cases."""

import numpy as np
import pytest

from m2l_l2m.metrics.motion_stats import compare_by_kind, motion_statistics, moving_joints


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


def test_count_cycles_reads_the_repetitions_of_a_joint():
    from m2l_l2m.metrics.motion_stats import count_cycles

    t = np.arange(60) / 10.0
    for cycles in (1, 2, 3, 5):
        motion = np.zeros((60, 3))
        motion[:, 1] = -np.cos(2 * np.pi * cycles * t / 6.0) + 0.05 * np.sin(37 * t)  # small wobble
        assert count_cycles(motion, 1) == cycles
    assert count_cycles(np.zeros((60, 3)), 1) == 0  # a still joint repeats nothing
    assert count_cycles(np.zeros((2, 3)), 0) == 0


def test_the_cycle_counter_learns_each_kinds_joint_and_crossings():
    from m2l_l2m.metrics.motion_stats import CycleCounter, count_fidelity

    t = np.arange(40) / 10.0

    def jump(n):  # noqa: ANN001, ANN202
        m = np.zeros((40, 3))
        m[:, 0] = -np.cos(2 * np.pi * 2 * n * t / 4.0)  # the most moving joint: two crossings a jump
        m[:, 1] = 0.5 * -np.cos(2 * np.pi * n * t / 4.0)  # one a jump
        return m

    recorded = [jump(n) for n in (1, 2, 3, 4)]
    counter = CycleCounter(candidates=2).fit(recorded, ["jump"] * 4, [1, 2, 3, 4])
    assert counter.fit_accuracy["jump"] == 1.0
    assert [counter.count(jump(n), "jump") for n in (1, 3, 5)] == [1, 3, 5]
    assert counter.count(jump(2), "wave") is None
    result = count_fidelity(counter, [jump(2), jump(1), jump(3)], [2, 3, None], ["jump"] * 3, recorded,
                            ["jump"] * 4, [1, 2, 3, 4])  # fmt: skip
    assert result == {"generated": 0.5, "n": 2, "recorded": 1.0, "n_recorded": 4}


def _from_rest(cycles: int, steps: int = 60, rest: int = 8) -> np.ndarray:
    """A sine of ``cycles`` periods that starts at rest and rises, between two still rests: [steps]."""
    x = np.zeros(steps)
    x[rest : steps - rest] = np.sin(2 * np.pi * cycles * np.arange(steps - 2 * rest) / (steps - 2 * rest))
    return x


def test_count_cycles_options_for_a_rise_from_rest_and_a_fast_wave():
    from m2l_l2m.metrics.motion_stats import count_cycles

    for cycles in (1, 3, 4):
        motion = _from_rest(cycles)[:, None]
        assert count_cycles(motion, 0, smooth=1) == cycles - 1  # the first rise has no dip before it
        assert count_cycles(motion, 0, smooth=1, start_below=True) == cycles
    fast = -np.cos(2 * np.pi * np.arange(40) / 3.3)[:, None]  # a wave of 3.3 steps a period
    assert count_cycles(fast, 0, smooth=1) == 12
    assert count_cycles(fast, 0) < 12  # the 3-step average smooths it away


def test_the_cycle_counter_reads_a_one_sided_kind_on_the_side_that_moves():
    from m2l_l2m.data.joints import KITML_JOINTS_SHORT
    from m2l_l2m.metrics.motion_stats import CycleCounter

    left, right = KITML_JOINTS_SHORT.index("LSz"), KITML_JOINTS_SHORT.index("RSz")

    def wipe(cycles: int, joint: int) -> np.ndarray:
        m = np.zeros((60, 48))  # the 44 joints and a root block
        m[:, joint] = _from_rest(cycles)
        return m

    recorded = [wipe(c, j) for c in (1, 2, 3, 4) for j in (left, right)]
    counter = CycleCounter(candidates=2).fit(recorded, ["wipe"] * 8, [1, 1, 2, 2, 3, 3, 4, 4])
    assert counter.fit_accuracy["wipe"] == 1.0 and counter.rules["wipe"].start_below
    assert [counter.count(wipe(5, j), "wipe") for j in (left, right)] == [5, 5]
    one_side_only = CycleCounter(candidates=2)
    one_side_only.partners = np.arange(48)  # as if the columns had no sides
    one_side_only.rules = counter.rules
    assert {one_side_only.count(wipe(5, j), "wipe") for j in (left, right)} == {0, 5}


def test_the_cycle_counter_rounds_halves_up():
    from m2l_l2m.metrics.motion_stats import CycleCounter, CycleRule

    counter = CycleCounter()
    counter.partners = np.arange(1)
    counter.rules["jump"] = CycleRule(joint=0, per=2, smooth=1, hysteresis=0.3, start_below=False)
    five = -np.cos(2 * np.pi * 5 * np.arange(50) / 50)[:, None]  # five crossings
    assert counter.count(five, "jump") == 3  # 2.5 -> 3, where round() gives 2


def test_repetitions_round_halves_up_for_ints_and_arrays():
    from m2l_l2m.metrics.motion_stats import repetitions

    assert int(repetitions(5, 2)) == 3 and int(repetitions(4, 2)) == 2 and int(repetitions(3, 1)) == 3
    assert repetitions(np.array([1, 2, 3, 5]), 2).tolist() == [1.0, 1.0, 2.0, 3.0]
