"""Whose is a miss of a sentence of several steps (research/step_generation.py): the verdict from
each clause's motion read alone."""

import numpy as np

from m2l_l2m.research.step_generation import piece_verdict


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
