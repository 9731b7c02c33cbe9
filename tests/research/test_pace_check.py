"""The pace check's table: periods of generated and recorded motions per kind and speed word."""

import pytest
import torch

from m2l_l2m.research.pace_check import pace_table, periods, scaled_pace


def test_pace_table_groups_by_kind_and_speed_and_pairs_the_periods():
    records = [
        {"kind": "walk", "speed": "slow", "generated": 1.0, "recorded": 1.6},
        {"kind": "walk", "speed": "slow", "generated": 1.2, "recorded": 1.4},
        {"kind": "walk", "speed": "-", "generated": 1.0, "recorded": 0.0},  # the recording has no cycle
        {"kind": "turn", "speed": "-", "generated": 0.0, "recorded": 0.0},
    ]
    rows = pace_table(records)
    assert [(r["kind"], r["speed"], r["n"]) for r in rows] == [("turn", "-", 1), ("walk", "-", 1), ("walk", "slow", 2)]
    turn, walk_unnamed, walk_slow = rows
    assert turn["generated_s"] is None and turn["ratio"] is None and turn["generated_cyclic"] == 0.0
    assert walk_unnamed["generated_s"] == 1.0 and walk_unnamed["recorded_s"] is None and walk_unnamed["ratio"] is None
    assert walk_slow["generated_s"] == 1.1 and walk_slow["recorded_s"] == 1.5
    assert walk_slow["ratio"] == round((1.0 / 1.6 + 1.2 / 1.4) / 2, 3)
    assert walk_slow["generated_cyclic"] == walk_slow["recorded_cyclic"] == 1.0


def test_pace_table_sets_the_pace_head_against_the_recording_where_every_record_has_one():
    records = [
        {"kind": "walk", "speed": "slow", "generated": 1.0, "recorded": 1.6, "head": 0.8},
        {"kind": "walk", "speed": "slow", "generated": 1.2, "recorded": 1.4, "head": 0.0},  # the head: no cycle
        {"kind": "jog", "speed": "-", "generated": 0.7, "recorded": 0.7, "head": None},  # a model without one
    ]
    jog, walk = pace_table(records)
    assert walk["head_cyclic"] == 0.5 and walk["head_s"] == 0.8 and walk["head_ratio"] == 0.5
    assert walk["ratio"] == round((1.0 / 1.6 + 1.2 / 1.4) / 2, 3)  # the generated columns as before
    assert "head_s" not in jog and "head_ratio" not in jog


def test_periods_are_in_seconds_over_the_action():
    t = torch.arange(50.0)
    frames = torch.zeros(2, 50, 1)
    frames[0, 10:40, 0] = torch.sin(2 * torch.pi * t[:30] / 6.0)  # a 0.6 s cycle between rests
    out = periods(frames, torch.tensor([50, 50]))
    assert abs(out[0] - 0.6) < 0.02 and out[1] == 0.0


def test_pace_table_keeps_the_sentences_that_name_a_count_apart():
    records = [
        {"kind": "wave", "speed": "-", "count": "named", "generated": 1.0, "recorded": 2.0},
        {"kind": "wave", "speed": "-", "generated": 2.0, "recorded": 2.0},  # no count key: names none
        {"kind": "wave", "speed": "-", "count": "-", "generated": 3.0, "recorded": 2.0},
    ]
    unnamed, named = pace_table(records)
    assert (unnamed["count"], unnamed["n"], unnamed["ratio"]) == ("-", 2, 1.25)
    assert (named["count"], named["n"], named["ratio"]) == ("named", 1, 0.5)


class _PacedModel:
    """A stand-in with the token model's ``predict``: the pace head's log period is log 4."""

    def predict(self, context):
        pace = torch.tensor([[1.0, float(torch.tensor(4.0).log())]]).expand(len(context), 2)
        return None, None, None, pace


def test_scaled_pace_multiplies_the_pace_heads_period_inside_the_block_only():
    model = _PacedModel()
    with scaled_pace(model, 1.5):
        pace = model.predict(torch.zeros(3, 8))[3]
        assert pace.shape == (3, 2) and torch.allclose(pace[:, 1].exp(), torch.full((3,), 6.0))
        assert torch.equal(pace[:, 0], torch.ones(3))  # whether there is a cycle: unchanged
    assert torch.allclose(model.predict(torch.zeros(1, 8))[3][0, 1].exp(), torch.tensor(4.0))
    with pytest.raises(ValueError, match="pace scale must be > 0"), scaled_pace(model, 0.0):
        pass
