"""The still-root check: which motions hold the root still, and how much joints and root move."""

import pytest
import torch

from m2l_l2m.research.still_roots import motion_records, still_table


def test_motion_records_read_a_still_root_and_the_movement_over_real_frames():
    frames = torch.zeros(2, 5, 3)  # 2 joints, then a root block of 1
    frames[0, :, 0] = torch.tensor([0.0, 1.0, 0.0, 1.0, 0.0])  # a joint swings, the root stays
    frames[1, :3, 2] = torch.tensor([0.0, 0.5, 1.0])  # the root moves over its 3 real frames
    frames[1, 3:, 2] = 9.0  # padding, never read
    first, second = motion_records(frames, torch.tensor([5, 3]), joints=2)
    assert first == {"still": True, "joints": 0.5, "root": 0.0}  # |diff| 1 on one of two joints
    assert second == {"still": False, "joints": 0.0, "root": 0.5}
    with pytest.raises(ValueError, match="no root block after 3 joints"):
        motion_records(frames, torch.tensor([5, 3]), joints=3)


def test_still_table_sets_each_kind_against_its_recordings():
    def rec(still: bool, joints: float, root: float) -> dict:
        return {"still": still, "joints": joints, "root": root}

    generated = [("walk", rec(False, 0.3, 0.9)), ("walk", rec(True, 0.5, 0.0)), ("wave", rec(True, 0.2, 0.0))]
    recorded = [("walk", rec(False, 0.5, 1.0)), ("wave", rec(True, 0.4, 0.0)), ("jog", rec(False, 1.0, 1.0))]
    jog, walk, wave = still_table(generated, recorded)
    assert walk == {"kind": "walk", "n_generated": 2, "n_recorded": 1, "generated_still": 0.5,
                    "recorded_still": 0.0, "joints_ratio": 0.8, "root_ratio": 0.45}  # fmt: skip
    assert wave["generated_still"] == wave["recorded_still"] == 1.0 and wave["joints_ratio"] == 0.5
    assert wave["root_ratio"] is None  # the recordings' root never moves
    assert jog["n_generated"] == 0 and jog["generated_still"] is None and jog["joints_ratio"] is None
