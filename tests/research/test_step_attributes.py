"""Each step's side, direction and count (research/step_attributes.py): the pieces and the scores."""

import numpy as np

from m2l_l2m.research.step_attributes import StepScores, score_steps, step_pieces


class Reader:
    """A step reader that reads the kinds it is given, frame by frame."""

    min_run = 2

    def __init__(self, kinds: list[str]) -> None:
        self.kinds = kinds

    def frame_kinds(self, motion: np.ndarray) -> list[str]:
        return self.kinds


class Counter:
    def count(self, motion: np.ndarray, kind: str) -> int:
        return len(motion) // 3


def test_a_motion_read_in_order_is_cut_at_the_reader_s_boundaries():
    motion = np.arange(10.0)[:, None]
    pieces = step_pieces(Reader(["walk"] * 4 + ["wave"] * 6), motion, ["walk", "wave"])
    assert [p[:, 0].tolist() for p in pieces] == [[0, 1, 2, 3], [4, 5, 6, 7, 8, 9]]
    assert step_pieces(Reader(["walk"] * 10), motion, ["walk", "wave"]) is None


def test_each_named_attribute_is_scored_and_a_motion_not_read_counts_as_missed():
    named = [{"kind": "walk", "side": None, "direction": "forward", "count": None},
             {"kind": "wave", "side": "left", "direction": None, "count": 2}]  # fmt: skip
    scores = StepScores()
    pieces = [np.zeros((4, 1)), np.zeros((6, 1))]  # the wave's 6 frames: counted as 2
    score_steps(scores, named, pieces, ["a man walks forward", "a man waves with the right hand"], Counter())
    score_steps(scores, named, None, [], Counter())
    summary = scores.summary()
    assert summary["direction"] == {"n": 2, "share": 0.5, "n_read": 1, "share_read": 1.0, "by_kind": {"walk": [1, 1]}}
    assert summary["side"] == {"n": 2, "share": 0.0, "n_read": 1, "share_read": 0.0, "by_kind": {"wave": [0, 1]}}
    assert summary["count"] == {"n": 2, "share": 0.5, "n_read": 1, "share_read": 1.0, "by_kind": {"wave": [1, 1]}}


class Judge:
    """An attribute judge that reads every side as left and every direction as forward."""

    def predict(self, motion: np.ndarray, kind: str, attribute: str) -> str:
        return {"side": "left", "direction": "forward"}[attribute]


def test_with_a_judge_sides_and_directions_are_its_reading_and_counts_the_counter_s():
    named = [{"kind": "walk", "side": None, "direction": "backward", "count": None},
             {"kind": "wave", "side": "left", "direction": None, "count": 2}]  # fmt: skip
    scores = StepScores()
    pieces = [np.zeros((4, 1)), np.zeros((6, 1))]
    score_steps(scores, named, pieces, ["a man walks backward", "a man waves with the right hand"], Counter(), Judge())
    summary = scores.summary()
    assert summary["direction"]["share"] == 0.0  # the description says backward, the judge forward
    assert summary["side"]["share"] == 1.0
    assert summary["count"]["share"] == 1.0


def test_clauses_alone_are_judged_a_piece_per_clause_and_another_number_of_clauses_is_missed(monkeypatch):
    from m2l_l2m.research import step_attributes, step_generation

    pieces = {"walks then waves": [np.zeros((4, 1)), np.zeros((6, 1))], "split once": [np.zeros((9, 1))]}
    monkeypatch.setattr(step_generation, "clause_pieces", lambda module, texts: [pieces[t] for t in texts])
    named = [{"kind": "walk", "side": None, "direction": "forward", "count": None},
             {"kind": "wave", "side": "left", "direction": None, "count": 2}]  # fmt: skip
    summary = step_attributes.clauses_alone(None, list(pieces), [named, named], Counter(), Judge())
    assert summary["direction"]["n"] == 2 and summary["direction"]["share"] == 0.5  # the second text is missed
    assert summary["count"]["share_read"] == 1.0  # 6 frames: 2 repetitions
