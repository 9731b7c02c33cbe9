"""Bootstrap intervals of corpus BLEU: the summed statistics are torchmetrics' corpus BLEU, resamples
are corpus BLEU of the resampled items, and the reference agreement on scripted cases."""

from __future__ import annotations

import numpy as np
import pytest

from m2l_l2m.metrics.bleu import corpus_bleu
from m2l_l2m.metrics.bleu_intervals import (
    bleu_from_statistics,
    bleu_interval,
    bleu_statistics,
    held_out_references,
    paired_ratio_interval,
    reference_agreement,
    resample_weights,
)

HYPOTHESES = [
    "a person walks forward slowly",
    "someone waves with the left hand",
    "a man jumps",  # shorter than its references: the brevity penalty bites
    "the subject turns around to the right",
]
REFERENCES = [
    ["a person walks forward", "someone is walking forwards slowly"],
    ["a human waves with the left hand two times"],
    ["a man is jumping forward twice", "somebody jumps forwards at a fast pace"],
    ["the subject turns to the right", "a woman turns around to the right"],
]


def test_summed_statistics_give_torchmetrics_corpus_bleu():
    stats = bleu_statistics(HYPOTHESES, REFERENCES)
    assert stats.shape == (4, 10)
    assert stats[2, -2:].tolist() == [3.0, 6.0]  # hypothesis length, closest reference length
    assert bleu_from_statistics(stats.sum(axis=0)) == pytest.approx(corpus_bleu(HYPOTHESES, REFERENCES), abs=1e-6)
    # long hypotheses: no brevity penalty
    long = [h + " and then stands still" for h in HYPOTHESES]
    assert bleu_from_statistics(bleu_statistics(long, REFERENCES).sum(0)) == pytest.approx(
        corpus_bleu(long, REFERENCES), abs=1e-6
    )


def test_a_weighted_sum_is_the_corpus_bleu_of_the_repeated_items():
    stats = bleu_statistics(HYPOTHESES, REFERENCES)
    weights = np.array([2.0, 0.0, 1.0, 1.0])
    repeated = [0, 0, 2, 3]
    expected = corpus_bleu([HYPOTHESES[i] for i in repeated], [REFERENCES[i] for i in repeated])
    assert bleu_from_statistics(weights @ stats) == pytest.approx(expected, abs=1e-6)


def test_no_match_of_some_order_gives_zero():
    stats = bleu_statistics(["x y z w"], [["a b c d"]])
    assert bleu_from_statistics(stats.sum(0)) == 0.0 == corpus_bleu(["x y z w"], [["a b c d"]])


def test_resample_weights_are_seeded_multiplicities():
    weights = resample_weights(7, 50, seed=3)
    assert weights.shape == (50, 7) and (weights.sum(axis=1) == 7).all()
    assert (weights == resample_weights(7, 50, seed=3)).all()
    assert not (weights == resample_weights(7, 50, seed=4)).all()


def test_interval_of_a_perfect_describer_is_a_point():
    perfect = [refs[0] for refs in REFERENCES]
    interval = bleu_interval(perfect, REFERENCES, resamples=200)
    assert (interval.value, interval.low, interval.high) == (1.0, 1.0, 1.0)


def test_interval_brackets_the_corpus_bleu_and_narrows_with_a_lower_level():
    hypotheses, references = HYPOTHESES * 5, REFERENCES * 5
    wide = bleu_interval(hypotheses, references, resamples=500, level=0.95)
    narrow = bleu_interval(hypotheses, references, resamples=500, level=0.5)
    assert wide.value == pytest.approx(corpus_bleu(hypotheses, references), abs=1e-6)
    assert wide.low <= narrow.low <= wide.value <= narrow.high <= wide.high
    assert wide.low < wide.high


def test_paired_ratio_of_a_describer_with_itself_is_exactly_one():
    ratio = paired_ratio_interval(HYPOTHESES, HYPOTHESES, REFERENCES, resamples=100)
    assert (ratio.value, ratio.low, ratio.high) == (1.0, 1.0, 1.0)
    baseline = HYPOTHESES[:3] + ["a woman turns"]
    ratio = paired_ratio_interval(HYPOTHESES, baseline, REFERENCES, resamples=100)
    assert ratio.value == pytest.approx(corpus_bleu(HYPOTHESES, REFERENCES) / corpus_bleu(baseline, REFERENCES))


def test_held_out_references_and_the_agreement():
    references = [["a b c d e", "a b c d e"], ["x y"], ["p q r s", "p q r t", "p q r s"]]
    held, rest = held_out_references(references)
    assert held == ["a b c d e", "a b c d e", "p q r s", "p q r t", "p q r s"]  # the one-reference motion is left out
    assert rest[3] == ["p q r s", "p q r s"]
    mine, same = held_out_references(references, ["a b c d e", "x y", "p q r t"])
    assert mine == ["a b c d e", "a b c d e", "p q r t", "p q r t", "p q r t"] and same == rest
    agreement = reference_agreement(references, ["a b c d e", "x y", "p q r t"])
    assert agreement["rows"] == 5
    assert agreement["references"] == pytest.approx(corpus_bleu(held, rest), abs=1e-6)
    assert agreement["hypotheses"] == pytest.approx(corpus_bleu(mine, rest), abs=1e-6)
    assert reference_agreement([["only one"]], ["only one"]) == {"rows": 0, "references": 0.0, "hypotheses": 0.0}


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="2 hypotheses for 1 reference lists"):
        bleu_statistics(["a", "b"], [["a"]])
    with pytest.raises(ValueError, match="item 1 has no references"):
        bleu_statistics(["a", "b"], [["a"], []])
    with pytest.raises(ValueError, match="level must lie in"):
        bleu_interval(HYPOTHESES, REFERENCES, level=1.5)
    with pytest.raises(ValueError, match="resamples must be positive"):
        bleu_interval(HYPOTHESES, REFERENCES, resamples=0)
    with pytest.raises(ValueError, match="baseline's BLEU is 0"):
        paired_ratio_interval(HYPOTHESES, ["zz"] * 4, REFERENCES)
