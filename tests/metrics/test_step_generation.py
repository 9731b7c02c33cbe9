"""The figures of the sentences of several steps (evaluation/step_generation.py): exact shares per
group, recordings beside the generated motions, the jerk at the boundaries read, and the table."""

import numpy as np
import pytest

from m2l_l2m.evaluation.reports import step_generation_markdown
from m2l_l2m.evaluation.step_generation import StepSentence, step_generation_figures

KINDS = {0: "walk", 1: "turn", 2: "wave"}


class CodedReader:
    """A step reader that reads a frame's kind from its first feature (0 walk, 1 turn, 2 wave)."""

    min_run = 2

    def frame_kinds(self, motion: np.ndarray) -> list[str]:
        return [KINDS[int(round(v))] for v in motion[:, 0]]


def _motion(*codes: int, frames: int = 6) -> np.ndarray:
    column = np.repeat(np.array(codes, float), frames)
    return np.stack([column, np.sin(np.arange(len(column)))], 1)


def test_shares_per_group_with_the_recordings_as_the_ceiling():
    sentences = [
        StepSentence(["walk", "turn"], False, _motion(0, 1), _motion(0, 1)),  # in order
        StepSentence(["walk", "turn"], False, _motion(0, 1), _motion(1, 0)),  # reversed
        StepSentence(["turn", "wave"], False, _motion(1, 2), _motion(1)),  # one step only
        StepSentence(["wave", "walk", "turn"], True, _motion(2, 0, 1), _motion(2, 0, 1)),
    ]
    out = step_generation_figures(CodedReader(), sentences)
    assert out["seen"] == {"n": 3, "generated": pytest.approx(1 / 3, abs=1e-4), "recorded": 1.0}
    assert out["held_out"] == {"n": 1, "generated": 1.0, "recorded": 1.0}
    # the one-step motion has no boundary: the jerk means are over the three that have one
    assert out["transitions"]["generated"]["peak"] > 0 and out["transitions"]["recorded"]["area"] > 0
    table = "\n".join(step_generation_markdown({"test": out}))
    assert "| test | 3 | 33.3% | 100.0% | 1 | 100.0% | 100.0% |" in table


def test_an_empty_group_has_no_share_and_a_missing_motion_is_refused():
    out = step_generation_figures(CodedReader(), [StepSentence(["walk", "turn"], False, _motion(0, 1), _motion(0, 1))])
    assert out["held_out"] == {"n": 0, "generated": None, "recorded": None}
    assert "| 0 | n/a | n/a |" in "\n".join(step_generation_markdown({"test": out}))
    with pytest.raises(ValueError, match="generated motion"):
        step_generation_figures(CodedReader(), [StepSentence(["walk", "turn"], False, _motion(0, 1))])
    assert step_generation_markdown({}) == []


def test_the_round_trips_figures_of_one_action_leave_the_motions_of_several_steps_out():
    from m2l_l2m.evaluation.l2m import RoundTrip
    from m2l_l2m.metrics.bleu import RankedBleu

    trip = RoundTrip(RankedBleu(1), generated=[["g0"], ["g1"], ["g2"]], descriptions=["a", "b", "c"],
                     ranked_descriptions=[["a"], ["b"], ["c"]], truths=[{"kind": "walk"}, {"kind": "walk+turn"},
                     {"kind": "wave"}], kinds=["walk", "walk+turn", "wave"], named_counts=[None, None, 2],
                     named_directions=["left", None, None], single=[True, False, True])  # fmt: skip
    one = trip.one_action()
    assert one.kinds == ["walk", "wave"] and one.generated == [["g0"], ["g2"]] and one.named_counts == [None, 2]
    assert one.descriptions == ["a", "c"] and one.single == [True, True] and one.bleu is trip.bleu
    everything = RoundTrip(RankedBleu(1), descriptions=["a"], single=[True])
    assert everything.one_action() is everything


def test_a_sentence_counts_as_one_of_steps_when_its_motion_is_and_it_names_two():
    from m2l_l2m.evaluation.kind_judging import is_one_action
    from m2l_l2m.evaluation.step_generation import step_sentence

    truth = {"kind": "walk+turn", "steps": [{"kind": "walk"}, {"kind": "turn"}], "held_out": True}
    recorded = _motion(0, 1)
    sentence = step_sentence(truth, "a person walks forward and then turns around", recorded)
    assert sentence.named == ["walk", "turn"] and sentence.held_out and sentence.generated is None
    assert sentence.recorded is recorded
    assert step_sentence(truth, "a person walks forward", recorded) is None  # names one step only
    assert step_sentence({"kind": "walk"}, "a person walks and then turns", recorded) is None  # one action
    assert step_sentence(None, "a person walks and then turns", recorded) is None
    assert is_one_action("walk") and not is_one_action("walk+turn")
