"""Does the tokenizer keep the kinds apart (research/code_kinds.py): the per-kind table of a small
case, and a tokenizer run judged on its own."""

import pytest

from m2l_l2m.errors import ConfigError
from m2l_l2m.research.code_kinds import code_kinds, kind_rows


def test_each_kind_gets_its_share_per_side_and_the_kind_named_instead():
    judged = {
        "recorded": [("bow", "bow"), ("bow", "bow"), ("stir", "stir")],
        "rebuilt": [("bow", "pushed"), ("bow", "bow"), ("stir", "kick")],
        "generated": [("bow", "pushed"), ("bow", "pushed"), ("bow", "squat")],
    }
    bow, stir = kind_rows(judged)
    assert bow == {"kind": "bow", "recorded": 1.0, "recorded_n": 2, "recorded_instead": None,
                   "rebuilt": 0.5, "rebuilt_n": 2, "rebuilt_instead": "pushed",
                   "rebuilt_joints": None, "rebuilt_joints_n": 0, "rebuilt_joints_instead": None,
                   "generated": 0.0, "generated_n": 3, "generated_instead": "pushed"}  # fmt: skip
    assert stir["rebuilt"] == 0.0 and stir["rebuilt_instead"] == "kick"
    assert stir["generated"] is None and stir["generated_n"] == 0


def test_a_tokenizer_run_is_judged_on_its_reconstructions_alone(tokenizer_run):
    result = code_kinds(str(tokenizer_run), "val")
    assert result["rows"] and result["mean"]["generated"] is None
    assert all(r["generated_n"] == 0 and r["recorded_n"] == r["rebuilt_n"] > 0 for r in result["rows"])
    assert 0.0 <= result["mean"]["rebuilt"] <= 1.0


def test_a_token_run_adds_its_rank1_motions_of_the_same_sentences(tokens_run):
    result = code_kinds(str(tokens_run), "val")
    assert sum(r["generated_n"] for r in result["rows"]) > 0
    assert 0.0 <= result["mean"]["generated"] <= 1.0


def test_the_generation_settings_reach_the_token_model(tokens_run):
    with pytest.raises(ConfigError, match="candidates"):
        code_kinds(str(tokens_run), "val", {"candidates": 20})  # candidates without rank=consensus
