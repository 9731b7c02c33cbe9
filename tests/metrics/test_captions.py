"""Caption metrics: CIDEr-D against hand-computed cases, ROUGE-L and BLEU@1 on small exact ones."""

from __future__ import annotations

import math

import pytest

from m2l_l2m.metrics.captions import caption_metrics, cider_d, cider_d_scores, ngram_counts, rouge_l


def test_ngram_counts_of_a_short_sentence():
    counts = ngram_counts("a b a", n=2)
    assert counts == {("a",): 2, ("b",): 1, ("a", "b"): 1, ("b", "a"): 1}


def test_cider_d_of_perfect_two_word_captions_is_five():
    # two items, no shared n-gram: every weight is log 2; unigram and bigram cosines are 1, the
    # 3- and 4-gram terms 0, so the mean over the four orders is 0.5, times 10
    scores = cider_d_scores(["a b", "c d"], [["a b"], ["c d"]])
    assert scores == pytest.approx([5.0, 5.0])


def test_cider_d_clips_and_penalises_the_length_by_hand():
    # "a" against "a b": unigram cosine log2*log2 / (log2 * sqrt(2) log2) = 1/sqrt(2); no bigram;
    # the lengths (bigram counts) differ by 1: a penalty exp(-1 / 72)
    expected = 10 * (1 / math.sqrt(2)) * math.exp(-1 / 72) / 4
    assert cider_d_scores(["a", "c d"], [["a b"], ["c d"]])[0] == pytest.approx(expected)
    # repeating a word does not pay: its weight is clipped to the reference's
    repeated = cider_d_scores(["a a a", "c d"], [["a b"], ["c d"]])[0]
    assert repeated < expected


def test_cider_d_gives_no_weight_to_n_grams_every_item_has():
    # "the" is in the references of both items: idf log(2/2) = 0
    assert cider_d(["the", "the"], [["the man"], ["the dog"]]) == 0.0
    assert cider_d(["the man", "the dog"], [["the man"], ["the dog"]]) > 0


def test_cider_d_averages_over_references():
    one = cider_d_scores(["a b", "c d"], [["a b"], ["c d"]])[0]
    two = cider_d_scores(["a b", "c d"], [["a b", "x y"], ["c d"]])[0]
    assert two == pytest.approx(one / 2, rel=0.05) and two < one


def test_cider_d_refuses_mismatched_or_empty_references():
    with pytest.raises(ValueError, match="2 candidates for 1"):
        cider_d_scores(["a", "b"], [["a"]])
    with pytest.raises(ValueError, match="at least one reference"):
        cider_d_scores(["a"], [[]])
    assert cider_d([], []) == 0.0


def test_rouge_l_takes_the_best_reference():
    # LCS with the first reference: 4 words; precision 1, recall 4/5
    score = rouge_l(["a person walks forward"], [["a person walks forward slowly", "someone walks"]])
    assert score == pytest.approx(2 * 1.0 * 0.8 / 1.8, abs=1e-4)


def test_caption_metrics_of_exact_descriptions():
    refs = [["a person walks forward", "someone walks"], ["a man waves his hand", "waving"]]
    metrics = caption_metrics(["a person walks forward", "a man waves his hand"], refs)
    assert set(metrics) == {"bleu1", "bleu4", "rouge_l", "cider"}
    assert metrics["bleu1"] == pytest.approx(1.0) and metrics["bleu4"] == pytest.approx(1.0)
    assert metrics["rouge_l"] == pytest.approx(1.0)
    assert metrics["cider"] > 0
