"""Where a describer's attention falls over the steps of a motion: the clause starts, the weight on
each step's frames and the figures of one reference, on small exact cases."""

import numpy as np

from m2l_l2m.research.second_step import clause_starts
from m2l_l2m.research.step_attention import reference_figures, span_masses


def test_each_later_clause_starts_at_its_connective():
    tokens = ["a", "person", "walks", "forward", "and", "then", "turns", "around", "and", "finally", "jumps"]
    assert clause_starts(tokens) == [0, 4, 8]
    assert clause_starts(["someone", "waves"]) == [0]


def test_span_masses_sum_the_weights_on_each_steps_frames_at_the_recordings_rate():
    weights = np.array([[0.5, 0.25, 0.25, 0.0], [0.0, 0.0, 0.5, 0.5]])  # frames 0, 10, 20, 30 at 100 Hz
    masses = span_masses(weights, [(0, 20), (15, 40)])
    np.testing.assert_allclose(masses, [[0.75, 0.25], [0.0, 1.0]])


def test_reference_figures_of_an_attention_that_follows_the_steps():
    tokens = ["a", "person", "walks", "and", "then", "turns"]  # clauses [0, 3) and [3, 6)
    weights = np.zeros((6, 4))
    weights[:3, 0] = 1.0  # the first clause looks at step 1 (frames 0 and 1)
    weights[3:, 3] = 1.0  # the second at step 2 (frames 2 and 3)
    figures = reference_figures(weights, tokens, [(0, 20), (20, 40)], length=4)
    assert figures == {"own_step": 1.0, "own_step_chance": 0.5, "later_at_end": 1.0, "later_covered": 0.0}


def test_a_caption_that_names_fewer_steps_than_the_motion_has_is_left_out():
    assert reference_figures(np.ones((3, 4)) / 4, ["a", "person", "walks"], [(0, 20), (20, 40)], 4) is None
