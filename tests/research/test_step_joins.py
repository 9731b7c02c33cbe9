"""Where two steps meet, how long does a motion stand still and what is it read as there
(research/step_joins.py)."""

import numpy as np
import pytest
from helpers import held_ramp

from m2l_l2m.research.step_joins import (
    inner_still_runs,
    join_report,
    step_stillness,
    still_threshold,
    stillness_by_kind,
    summarise,
)


def test_inner_still_runs_leave_out_the_runs_at_either_end():
    speed = np.array([0, 0, 1, 1, 0, 0, 0, 1, 0, 0], dtype=float)
    assert inner_still_runs(speed, 0.5) == [(4, 7)]
    assert inner_still_runs(np.zeros(5), 0.5) == []


def test_the_threshold_is_a_quantile_of_the_recordings_first_frames():
    standing = np.zeros((10, 2))
    moving = held_ramp([])  # speed 1 from its first frame
    assert still_threshold([standing, moving], quantile=0.0) == 0.0
    assert still_threshold([standing, moving], quantile=1.0) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="at least one recording"):
        still_threshold([])


def test_a_join_report_counts_the_still_frames_and_what_is_read_there():
    motion = held_ramp([(8, 14)])  # still from frame 8 on for 6 frames (a little less after smoothing)
    labels = ["walk"] * 9 + ["pushed"] * 4 + ["wave"] * 7
    report = join_report(motion, labels, ["walk", "wave"], threshold=0.5, joins=[16], window=4)
    assert report["longest"] == report["still_frames"] == 6  # frames 7-12 still: speeds 0.33, 0, 0, 0, 0, 0.33
    assert report["still_at_joins"] == 1  # frame 12 only lies within 4 frames of the join at 16
    assert report["foreign_in_still"] == {"pushed": 4}
    assert (report["unnamed_frames"], report["unnamed_in_still"], report["unnamed_at_joins"]) == (4, 4, 1)
    assert join_report(motion, labels, ["walk", "wave"], 0.5, joins=[])["still_at_joins"] == 0


def test_the_summary_means_over_motions_and_counts_stands_the_reader_can_read():
    reports = [
        {"still_frames": 10, "still_at_joins": 4, "longest": 10, "foreign_in_still": {"pushed": 6},
         "unnamed_frames": 8, "unnamed_in_still": 6, "unnamed_at_joins": 2},
        {"still_frames": 0, "still_at_joins": 0, "longest": 0, "foreign_in_still": {}, "unnamed_frames": 0,
         "unnamed_in_still": 0, "unnamed_at_joins": 0},
    ]  # fmt: skip
    summary = summarise(reports, min_run=8)
    assert summary["n"] == 2
    assert (summary["still_frames"], summary["longest"], summary["with_a_readable_stand"]) == (5.0, 5.0, 0.5)
    assert summary["still_at_joins"] == 2.0
    assert (summary["unnamed_share_in_still"], summary["unnamed_share_at_joins"]) == (0.75, 0.25)
    assert summary["unnamed_kinds_in_still"] == {"pushed": 6}
    assert summarise([], min_run=8) == {"n": 0}


def test_step_stillness_gives_each_step_its_share_of_the_inner_still_frames():
    motion = held_ramp([(8, 14)])  # frames 7-12 still (as in the join report's test)
    rows = step_stillness(motion, ["walk", "pushed", "wave"], begins=[5, 10], threshold=0.5)
    assert rows == [
        {"kind": "walk", "frames": 5, "still": 0, "longest": 0},
        {"kind": "pushed", "frames": 5, "still": 3, "longest": 3},  # frames 7, 8, 9
        {"kind": "wave", "frames": 10, "still": 3, "longest": 3},  # frames 10, 11, 12
    ]
    assert step_stillness(motion, ["walk", "wave"], begins=[5, 10], threshold=0.5) == []  # a start too many


def test_stillness_by_kind_pools_the_frames_of_each_kind():
    rows = [
        {"kind": "pushed", "frames": 10, "still": 6, "longest": 6},
        {"kind": "walk", "frames": 30, "still": 0, "longest": 0},
        {"kind": "pushed", "frames": 10, "still": 2, "longest": 1},
    ]
    by_kind = stillness_by_kind(rows)
    assert list(by_kind) == ["pushed", "walk"]
    assert by_kind["pushed"] == {"steps": 2, "still_share": 0.4, "longest": 3.5}
    assert by_kind["walk"] == {"steps": 1, "still_share": 0.0, "longest": 0.0}
    assert stillness_by_kind([]) == {}
