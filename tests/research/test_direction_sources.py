"""The round trip's directions split by whether the sentence names one, and the silent ones' ceiling."""

import pytest

from m2l_l2m.research.direction_sources import direction_sources


def _row(motion: str, split: str, sentence: str, rank1: str) -> dict:
    return {"id": motion, "split": split, "sentence": sentence, "roundtrip": [{"text": rank1, "log_prob": -1.0}]}


TRUTHS = {
    "a": {"kind": "walk", "direction": "backward"},
    "b": {"kind": "walk", "direction": "backward"},
    "c": {"kind": "walk", "direction": "forward"},
    "t1": {"kind": "walk", "direction": "backward"},
    "t2": {"kind": "walk", "direction": "forward"},
    "t3": {"kind": "walk", "direction": "forward"},
    "t4": {"kind": "walk", "direction": "left"},
}
ROWS = [
    # training sentences that name no direction: walks went backward twice, forward once
    _row("a", "train", "a person walks", "a person walks forward"),
    _row("b", "train", "someone is walking", "a person walks"),
    _row("c", "train", "a person walks", "a person walks forward"),
    _row("c", "train", "a person walks forward", "a person walks forward"),  # names one: not in the prior
    # test
    _row("t1", "test", "a person walks backwards", "a person walks backwards"),  # named, right
    _row("t2", "test", "a person walks forward", "a person walks backwards"),  # named, wrong
    _row("t3", "test", "a person walks", "a person walks forward"),  # silent, right; the prior says backward
    _row("t4", "test", "a person walks", "a person walks backwards"),  # silent, wrong; the prior: wrong too
    _row("t1", "test", "a person walks", "a person walks"),  # the description names none: not counted
]


def test_named_and_silent_sentences_are_scored_apart() -> None:
    out = direction_sources(ROWS, TRUTHS)
    assert out["named"] == {"hits": 1, "n": 2, "share": 0.5}
    assert out["silent"] == {"hits": 1, "n": 2, "share": 0.5}
    assert out["all"] == {"hits": 2, "n": 4, "share": 0.5}
    # the prior's majority (backward) matches neither silent recording (forward, left)
    assert out["silent_ceiling"] == 0.0
    assert out["all_ceiling"] == pytest.approx(2 / 4)


def test_another_split_and_an_empty_one() -> None:
    out = direction_sources(ROWS, TRUTHS, split="train")
    assert out["silent"]["n"] == 2 and out["named"]["n"] == 1  # row b's description names none
    assert out["silent_ceiling"] == 0.5  # a: backward (the majority), c: forward
    empty = direction_sources(ROWS, TRUTHS, split="val")
    assert empty["all"] == {"hits": 0, "n": 0, "share": None} and empty["all_ceiling"] is None


def test_without_train_rows_there_is_no_prior_and_no_ceiling() -> None:
    test_only = [r for r in ROWS if r["split"] == "test"]
    out = direction_sources(test_only, TRUTHS)
    assert out["all"] == {"hits": 2, "n": 4, "share": 0.5}  # the scores do not need the prior
    assert out["silent_ceiling"] is None and out["all_ceiling"] is None
