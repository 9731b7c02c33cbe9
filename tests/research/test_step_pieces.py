"""Whose is a miss of a sentence of several steps (research/step_generation.py): the verdict from
each clause's motion read alone."""

from types import SimpleNamespace

import numpy as np

from m2l_l2m.research.step_generation import miss_report, piece_verdict


class _Reader:
    """Reads a motion as the steps written in its first cell's digits (0: walk, 1: turn, 2: wave)."""

    kinds = ("walk", "turn", "wave")

    def read(self, motion: np.ndarray) -> list[str]:
        return [self.kinds[int(d)] for d in str(int(motion[0, 0]))]


def _piece(code: int) -> np.ndarray:
    return np.full((3, 2), float(code))


def test_a_miss_is_the_joinings_when_every_clause_alone_reads_as_its_step():
    assert piece_verdict(_Reader(), ["walk", "turn"], [_piece(0), _piece(1)]) == "clauses_right_alone"


def test_a_miss_is_the_clauses_when_one_reads_otherwise_or_as_two_steps():
    assert piece_verdict(_Reader(), ["walk", "turn"], [_piece(0), _piece(2)]) == "clause_wrong_alone"
    assert piece_verdict(_Reader(), ["walk", "turn"], [_piece(0), _piece(12)]) == "clause_wrong_alone"  # turn, wave


def test_a_miss_is_the_splitters_when_the_clauses_are_not_one_per_step():
    assert piece_verdict(_Reader(), ["walk", "turn", "wave"], [_piece(0), _piece(12)]) == "split_otherwise"


def test_the_miss_report_counts_how_each_reading_misses_and_shows_the_first():
    sentences = [SimpleNamespace(named=["walk", "turn"], held_out=h) for h in (False, True, False, False)]
    reads = [["walk", "turn"], ["walk", "turn", "walk"], ["walk"], ["turn", "walk"]]
    report = miss_report(sentences, reads, shown=2)
    assert {k: report[k] for k in ("fewer", "more", "as_many")} == {"fewer": 1, "more": 1, "as_many": 1}
    assert report["examples"] == [{"named": "walk>turn", "read": "walk>turn>walk", "held_out": True},
                                  {"named": "walk>turn", "read": "walk", "held_out": False}]  # fmt: skip
