"""research.gait_fidelity: the columns' body parts, the judge's feature groups, what a reconstruction
keeps of a group, and which group put back from the recording lets a judge name the kind again."""

import numpy as np
import pytest

from m2l_l2m.research.gait_fidelity import column_parts, feature_groups, gait_rows, kept_share, swap_recovery


def test_columns_fall_into_body_parts_by_the_mmm_name():
    parts = column_parts(("BPx", "LKx", "RSy", "REx", "LAz", "BLNx", "RWx"), root_columns=2)
    assert parts == ["torso", "legs", "arms", "arms", "legs", "torso", "arms", "root", "root"]


def test_feature_groups_index_each_statistic_block_of_the_judge_features():
    groups = feature_groups(["legs", "arms", "legs"])  # F = 3: features [mean x3, std x3, velocity x3, range x3]
    assert groups[("mean", "legs")].tolist() == [0, 2]
    assert groups[("velocity", "arms")].tolist() == [7]
    assert groups[("range", "legs")].tolist() == [9, 11]
    assert groups[("std", "all")].tolist() == [3, 4, 5]
    assert groups[("all", "arms")].tolist() == [1, 4, 7, 10]
    assert len(groups) == 4 * 2 + 4 + 2


def test_kept_share_is_a_ratio_for_spreads_and_a_shift_for_means():
    recorded, rebuilt = np.array([[1.0, 3.0], [2.0, 2.0]]), np.array([[0.5, 1.5], [1.0, 1.0]])
    assert kept_share(recorded, rebuilt, "range") == pytest.approx(0.5)
    assert kept_share(recorded, rebuilt, "mean") == pytest.approx(1.0)  # mean |difference|: (0.5 + 1.5 + 1 + 1) / 4


def _first_feature_judge(x: np.ndarray) -> list[str]:
    """A judge that reads only feature 0: above 0.5 a jog, else a run."""
    return ["jog" if v > 0.5 else "run" for v in x[:, 0]]


def test_swap_recovery_finds_the_group_that_the_judge_reads():
    recorded = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    rebuilt = np.array([[0.0, 5.0], [1.0, 5.0], [0.2, 5.0]])  # two of three judged a run
    groups = {("mean", "legs"): np.array([0]), ("mean", "arms"): np.array([1])}
    out = swap_recovery(_first_feature_judge, recorded, rebuilt, ["jog"] * 3, groups)
    assert out == {("mean", "legs"): 1.0, ("mean", "arms"): 0.0}
    assert swap_recovery(_first_feature_judge, recorded, recorded, ["jog"] * 3, groups) == dict.fromkeys(groups)


def test_gait_rows_report_each_gait_present():
    recorded = np.array([[1.0, 2.0], [1.0, 2.0], [0.0, 2.0]])
    rebuilt = np.array([[0.0, 2.0], [1.0, 1.0], [0.0, 4.0]])
    kinds = ["jog", "jog", "run"]
    groups = {("range", "legs"): np.array([0]), ("range", "arms"): np.array([1])}
    periods = np.array([[10.0, 11.0], [10.0, 0.0], [8.0, 8.0]])
    rows = gait_rows(_first_feature_judge, recorded, rebuilt, kinds, groups, periods)
    assert [r["kind"] for r in rows] == ["jog", "run"]
    jog, run = rows
    assert (jog["n"], jog["recorded_right"], jog["rebuilt_right"], jog["rebuilt_instead"]) == (2, 1.0, 0.5, {"run": 1})
    assert jog["period_kept"] == 1.1  # only the first has a period on both sides
    assert jog["groups"]["range/legs"] == {"kept": 0.5, "recovers": 1.0}
    assert jog["groups"]["range/arms"] == {"kept": 0.75, "recovers": 0.0}
    assert run["groups"]["range/arms"] == {"kept": 2.0, "recovers": None} and "recorded_chance" not in run


def test_judged_features_name_the_most_important_with_each_gait_median():
    from m2l_l2m.research.gait_fidelity import judged_features

    importances = np.array([0.1, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.4])  # F = 2 columns, [mean x2, std x2, ...]
    recorded = np.arange(24, dtype=float).reshape(3, 8)
    rebuilt = recorded + 1.0
    rows = judged_features(importances, ["LKx", "root_up_velocity"], recorded, rebuilt, ["jog", "jog", "run"], top=2)
    assert [r["feature"] for r in rows] == ["std/LKx", "range/root_up_velocity"]
    assert rows[0]["recorded"] == {"jog": 6.0, "run": 18.0} and rows[0]["rebuilt"] == {"jog": 7.0, "run": 19.0}
    assert rows[1]["importance"] == 0.4 and "walk" not in rows[1]["recorded"]


def test_the_legs_amplitude_is_read_over_the_middle_third():
    from m2l_l2m.research.gait_fidelity import leg_amplitude

    frames = np.zeros((9, 3))
    frames[3:6, 0] = [1.0, -1.0, 1.0]  # the middle third of column 0 swings, the rest is still
    frames[:3, 1] = 5.0  # a column outside the legs and outside the middle third
    assert leg_amplitude(frames, np.array([0])) == pytest.approx(np.std([1.0, -1.0, 1.0]))
    assert leg_amplitude(frames, np.array([0, 2])) == pytest.approx(np.std([1.0, -1.0, 1.0]) / 2)


def test_amplitude_kept_tells_a_kept_amplitude_from_a_typical_one():
    from m2l_l2m.research.gait_fidelity import amplitude_kept

    recorded = np.array([1.0, 2.0, 3.0, 4.0])
    kept = amplitude_kept(np.stack([recorded, 2 * recorded], axis=1))
    assert kept == {"r": 1.0, "slope": 2.0, "rmse": pytest.approx(np.sqrt(7.5), abs=1e-3)}
    typical = amplitude_kept(np.stack([recorded, np.full(4, 2.5)], axis=1))
    assert typical["r"] == 0.0 and typical["slope"] == pytest.approx(0.0, abs=1e-9)
    assert amplitude_kept(np.array([[1.0, 1.0], [1.0, 2.0]]))["r"] is None
