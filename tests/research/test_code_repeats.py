"""The code-repeat check: how often generated and recorded code sequences repeat a code, and how
much their decoded joints move."""

from collections import Counter

import torch

from m2l_l2m.research.code_repeats import (
    code_counts,
    code_pairs,
    code_repeats,
    histogram_overlap,
    joint_movement,
    repeat_table,
    sequence_records,
)


def test_sequence_records_count_repeats_and_distinct_codes_over_real_codes():
    codes = torch.tensor([[3, 3, 3, 5], [7, 1, 7, 9], [4, 0, 0, 0]])
    first, second, third = sequence_records(codes, torch.tensor([4, 3, 1]))
    assert first == {"repeats": 2 / 3, "distinct": 0.5, "codes": 4.0}
    assert second == {"repeats": 0.0, "distinct": 2 / 3, "codes": 3.0}  # the 9 is padding
    assert third == {"repeats": 0.0, "distinct": 1.0, "codes": 1.0}


def test_pairs_seen_in_training_are_counted_over_real_codes():
    known = code_pairs(torch.tensor([[1, 2, 3, 9], [3, 3, 0, 0]]), torch.tensor([3, 2]))
    assert known == {(1, 2), (2, 3), (3, 3)}  # (3, 9) is padding
    first, second, third = sequence_records(torch.tensor([[1, 2, 4], [3, 3, 3], [7, 0, 0]]), torch.tensor([3, 3, 1]),
                                            known)  # fmt: skip
    assert first["seen"] == 0.5 and second["seen"] == 1.0 and third["seen"] == 1.0  # one code: no pair to miss
    assert "seen" not in sequence_records(torch.tensor([[1, 2]]), torch.tensor([2]))[0]


def test_joint_movement_reads_the_joints_over_real_frames():
    frames = torch.zeros(2, 4, 3)
    frames[0, :, 0] = torch.tensor([0.0, 2.0, 0.0, 2.0])  # joint 0 swings by 2; column 2 is not a joint
    frames[0, :, 2] = torch.tensor([0.0, 9.0, 0.0, 9.0])
    frames[1, 1:, 1] = 5.0  # only padding after its one frame
    assert joint_movement(frames, torch.tensor([4, 1]), joints=2) == [1.0, 0.0]


def test_repeat_table_sets_each_kind_against_its_recordings():
    def gen(repeats: float, movement: float) -> dict:
        return {"repeats": repeats, "distinct": 0.5, "codes": 10.0, "movement": movement}

    generated = [("walk", gen(0.4, 0.3)), ("walk", gen(0.2, 0.5))]
    recorded = [("walk", {**gen(0.1, 0.5), "rebuilt": 0.45}), ("wave", {**gen(0.3, 0.0), "rebuilt": 0.0})]
    walk, wave = repeat_table(generated, recorded)
    assert walk["repeats_generated"] == 0.3 and walk["repeats_recorded"] == 0.1
    assert walk["movement_ratio"] == 0.8 and walk["rebuilt_ratio"] == 0.9
    assert "seen_generated" not in walk  # no record holds it
    assert (walk["n_generated"], walk["n_recorded"]) == (2, 1)
    assert wave["n_generated"] == 0 and wave["repeats_generated"] is None
    assert wave["movement_ratio"] is None and wave["rebuilt_ratio"] is None  # its recordings do not move


def test_code_repeats_on_a_token_run(tokens_run):
    plain = code_repeats(str(tokens_run), "test")
    rows = plain["rows"]
    assert rows and all(r["n_recorded"] > 0 for r in rows)
    assert sum(r["n_generated"] for r in rows) > 0
    generated = [r for r in rows if r["n_generated"]]
    assert all(0.0 <= r["repeats_generated"] <= 1.0 and 0.0 < r["distinct_generated"] <= 1.0 for r in generated)
    assert all(0.0 <= r["seen_recorded"] <= 1.0 for r in rows)
    train = code_repeats(str(tokens_run), "train")["rows"]  # every recorded training pair is a training pair
    assert all(r["seen_recorded"] == 1.0 for r in train)
    never = code_repeats(str(tokens_run), "test", repeat_penalty=1e4)  # a code never follows itself
    assert all(r["repeats_generated"] == 0.0 for r in never["rows"] if r["n_generated"])
    assert never["generation"] == {"repeat_penalty": 1e4}


def test_code_counts_and_their_overlap():
    pooled = code_counts(torch.tensor([[1, 1, 2, 9], [2, 0, 0, 0]]), torch.tensor([3, 1]))
    assert pooled == Counter({1: 2, 2: 2})  # the 9 and the zeros are padding
    assert histogram_overlap(pooled, Counter({1: 1, 3: 3})) == 0.25  # min(1/2, 1/4) on code 1
    assert histogram_overlap(pooled, Counter({2: 5, 1: 5})) == 1.0
    assert histogram_overlap(pooled, Counter({7: 1})) == 0.0
    assert histogram_overlap(Counter(), pooled) is None


def test_code_repeats_by_speed_groups_kind_and_speed(tokens_run):
    rows = code_repeats(str(tokens_run), "test", by_speed=True)["rows"]
    speeds = {r["kind"].rsplit(" ", 1)[1] for r in rows}
    assert speeds <= {"slow", "normal", "fast"} and len(rows) > len({r["kind"].split()[0] for r in rows})
    recorded = [r["overlap_recorded"] for r in rows if r["overlap_recorded"] is not None]
    assert recorded and all(0.0 <= v <= 1.0 for v in recorded)
    train = code_repeats(str(tokens_run), "train", by_speed=True)["rows"]  # its own distribution
    assert all(r["overlap_recorded"] == 1.0 for r in train)
