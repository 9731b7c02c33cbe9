"""The token oracles' summaries on exact small cases (the oracles end to end: tests/lit/test_tokens.py)."""

import numpy as np

from m2l_l2m.evaluation.tokenizer import _velocity_by_kind, judge_by_kind
from m2l_l2m.research.count_samples import sample_shares
from m2l_l2m.research.token_oracles import repeat_summary


def test_repeat_summary_counts_hits_bias_and_confusion():
    summary = repeat_summary([(3, 3), (3, 2), (2, 2), (5, 3)])
    assert summary["repeats"] == 0.5 and summary["repeats_named"] == 4
    assert summary["repeats_bias"] == (0 - 1 + 0 - 2) / 4
    assert summary["repeats_confusion"] == {2: {2: 1}, 3: {2: 1, 3: 1}, 5: {3: 1}}
    empty = repeat_summary([])
    assert empty["repeats"] is None and empty["repeats_bias"] is None and empty["repeats_named"] == 0


def test_reconstructions_velocity_per_kind_is_a_ratio_to_the_recordings():
    rng = np.random.default_rng(0)
    recorded = [rng.normal(size=(20, 5)).cumsum(0) for _ in range(4)]
    kinds = ["wave", "wave", "kick", "kick"]
    same = _velocity_by_kind(recorded, recorded, kinds)
    assert same["ratio"] == {"kick": 1.0, "wave": 1.0} and same["within_25pct"] == 1.0
    halved = [m.copy() for m in recorded]
    halved[2:] = [m * 0.5 for m in recorded[2:]]  # the kicks come back at half their speed
    slow = _velocity_by_kind(halved, recorded, kinds)
    assert slow["ratio"]["kick"] == 0.5 and slow["ratio"]["wave"] == 1.0 and slow["within_25pct"] == 0.5


def test_the_judge_per_kind_on_reconstructions_says_what_each_kind_is_taken_for():
    class StillOrNot:  # names a motion "kick" when it moves, else "pushed"
        def predict(self, motions):
            return ["kick" if np.abs(np.diff(m, axis=0)).mean() > 0.1 else "pushed" for m in motions]

    moving, still = np.arange(10.0)[:, None] * np.ones((1, 3)), np.zeros((10, 3))
    kinds = ["kick", "kick", "pushed", "pushed"]
    result = judge_by_kind(StillOrNot(), [moving, still, still, still], [moving, moving, still, still], kinds)
    assert result["recorded"] == 1.0 and result["rebuilt"] == 0.75
    assert result["per_kind"] == {"kick": 0.5, "pushed": 1.0}
    assert result["taken_for"] == {"kick": "pushed", "pushed": None}


def test_sample_shares_tell_rank_one_any_agreement_and_spread():
    sentences = [
        {"named": 3, "samples": [3, 3, 3]},  # right and firm
        {"named": 4, "samples": [2, 4, 5]},  # right only at rank 2, spread 3
        {"named": 5, "samples": [2, 2, 2]},  # firm and wrong: paced wrongly
    ]
    shares = sample_shares(sentences)
    assert shares["rank1"] == 1 / 3 and shares["any"] == 2 / 3 and shares["agree"] == 2 / 3
    assert shares["spread"] == {0: 2, 3: 1}
    assert sample_shares([])["rank1"] is None
