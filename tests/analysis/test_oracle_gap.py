"""The oracle gap: what a side or direction word could tell about a motion, in nats per frame."""

import json
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.analysis.oracle_gap import oracle_gap_markdown, oracle_gaps, pair_gap, progress_bins
from m2l_l2m.cli.main import main


def test_progress_bins_cover_the_motion_in_order_with_a_frame_each_at_least():
    motion = np.arange(10.0)[:, None]
    assert [b[:, 0].tolist() for b in progress_bins(motion, 5)] == [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]
    short = progress_bins(np.arange(3.0)[:, None], 5)
    assert len(short) == 5 and all(len(b) >= 1 for b in short) and short[0][0, 0] == 0 and short[-1][-1, 0] == 2
    with pytest.raises(ValueError, match="at least 1"):
        progress_bins(motion, 0)
    with pytest.raises(ValueError, match="without frames"):
        progress_bins(np.zeros((0, 2)), 3)


def test_pair_gap_of_a_small_case_by_hand():
    # one feature; each motion constant: a = 1.0 and 1.2, b = -1.0 and -1.2 (4 frames each, 2 bins)
    group_a = [np.full((4, 1), 1.0), np.full((4, 1), 1.2)]
    group_b = [np.full((4, 1), -1.0), np.full((4, 1), -1.2)]
    result = pair_gap(group_a, group_b, bins=2)
    # per bin: means 1.1 and -1.1; frames' pooled variance 8 x 0.01 / (8 - 2); the means' noise
    # 0.02 / 2 per group; gap = ((2.2)^2 - 0.02) / (2 x 0.08 / 6)
    expected = (2.2**2 - 0.02) / (2 * 0.08 / 6)
    assert result["gap"] == pytest.approx(expected) and result["per_bin"] == pytest.approx([expected, expected])
    assert result["per_feature"] == pytest.approx([expected]) and result["motions"] == (2, 2)
    with pytest.raises(ValueError, match="at least 2 motions"):
        pair_gap(group_a[:1], group_b)


def test_pair_gap_is_near_zero_for_groups_from_one_distribution():
    rng = np.random.default_rng(0)
    draw = lambda: [rng.normal(size=(20, 3)) for _ in range(40)]  # noqa: E731
    assert abs(pair_gap(draw(), draw(), bins=4)["gap"]) < 0.05


def test_oracle_gaps_per_kind_and_word_pair_with_the_features_that_carry_them():
    rng = np.random.default_rng(1)
    motions, truths = [], []
    for direction, sign in (("left", 1.0), ("right", -1.0)):
        for _ in range(5):  # a turn: feature 1 carries the side, feature 0 is noise
            motions.append(np.stack([rng.normal(size=30), sign * np.ones(30) + 0.1 * rng.normal(size=30)], 1))
            truths.append({"kind": "turn", "side": None, "direction": direction})
    motions.append(np.zeros((30, 2)))  # a lone wave: too few motions for a pair
    truths.append({"kind": "wave", "side": "left", "direction": None})
    gaps = oracle_gaps(motions, truths, ["noise", "yaw"], bins=3, top=1)
    assert list(gaps) == ["turn"] and list(gaps["turn"]) == ["left/right"]
    turn = gaps["turn"]["left/right"]
    assert turn["attribute"] == "direction" and turn["motions"] == [5, 5] and turn["gap"] > 100
    assert [name for name, _ in turn["top_features"]] == ["yaw"]
    assert "| turn | left/right | 5 / 5 |" in oracle_gap_markdown(gaps)
    with pytest.raises(ValueError, match="2 truths"):
        oracle_gaps(motions, truths[:2], ["noise", "yaw"])
    with pytest.raises(ValueError, match="min_motions"):
        oracle_gaps(motions, truths, ["noise", "yaw"], min_motions=1)


def test_the_command_on_a_smoke_checkpoint_writes_its_table(l2m_run: Path, tmp_path: Path, capsys):
    assert main(["analyze", "oracle-gap", str(l2m_run), "--min-motions", "2", "--bins", "4",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    saved = json.loads((tmp_path / "oracle_gap.json").read_text())
    assert saved["split"] == "train" and saved["bins"] == 4 and isinstance(saved["gaps"], dict)
    assert (tmp_path / "oracle_gap.md").read_text().startswith("# Oracle gap: ")
    assert "| kind | words | motions |" in capsys.readouterr().out
