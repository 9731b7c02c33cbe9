"""The step reader fit on a corpus of several steps and read on its other splits, end to end."""

import pytest

from m2l_l2m.research.step_reading import step_reading


@pytest.mark.slow
def test_step_reading_reports_each_group_of_each_split(tmp_path):
    result = step_reading("tiny_steps", 0, data_root=str(tmp_path), splits=("test",))
    test = result["test"]
    assert set(test) == {"seen", "held_out", "single", "confused", "recorded_transitions"}
    assert test["held_out"]["n"] >= 1 and sum(test[g]["n"] for g in ("seen", "held_out", "single")) >= 6
    assert all(test[g]["exact"] is None or 0.0 <= test[g]["exact"] <= 1.0 for g in ("seen", "held_out", "single"))
    jerk = test["recorded_transitions"]
    assert jerk["motions"] >= 1 and jerk["true_peak"] > 0 and jerk["true_area"] > 0
    assert result["fit_seconds"] >= 0 and result["root_features"] is True
