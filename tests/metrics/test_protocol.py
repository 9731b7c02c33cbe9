"""The text-to-motion protocol's measures on scripted embeddings."""

from __future__ import annotations

import numpy as np
import pytest

from m2l_l2m.metrics.protocol import (
    Estimate,
    diversity,
    fid,
    mm_dist,
    multimodality,
    protocol_row,
    r_precision,
    repeated,
)


def test_a_perfect_matcher_retrieves_every_text_first():
    rng = np.random.default_rng(0)
    motion = rng.normal(size=(96, 8))
    assert r_precision(motion.copy(), motion, np.random.default_rng(1)).tolist() == [1.0, 1.0, 1.0]


def test_a_random_matcher_retrieves_about_k_in_32():
    rng = np.random.default_rng(0)
    text, motion = rng.normal(size=(32 * 400, 8)), rng.normal(size=(32 * 400, 8))
    hits = r_precision(text, motion, np.random.default_rng(1))
    assert hits == pytest.approx([1 / 32, 2 / 32, 3 / 32], abs=0.006)


def test_r_precision_drops_the_last_partial_batch_and_refuses_too_few_pairs():
    motion = np.eye(40)
    text = motion.copy()
    text[[0, 1]] = text[[1, 0]]  # two texts swapped
    values = {tuple(r_precision(text, motion, np.random.default_rng(s))) for s in range(20)}
    assert all(len(v) == 3 for v in values) and len(values) > 1  # 8 pairs left out, which ones varies
    with pytest.raises(ValueError, match="batches of 32"):
        r_precision(np.eye(31), np.eye(31), np.random.default_rng(0))
    with pytest.raises(ValueError, match="must match"):
        r_precision(np.eye(32), np.eye(33)[:32, :33], np.random.default_rng(0))


def test_fid_of_identical_sets_is_zero_and_grows_with_a_shift():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(500, 4))
    assert fid(a, a) == pytest.approx(0.0, abs=1e-6)
    shifted = [fid(a, a + d) for d in (0.5, 1.0, 2.0)]
    assert shifted == pytest.approx([4 * 0.25, 4 * 1.0, 4 * 4.0], rel=1e-6)  # the squared shift of the mean
    assert fid(a, 2 * a) > 1.0  # a wider spread counts too


def test_mm_dist_diversity_and_multimodality_on_scripted_embeddings():
    text = np.zeros((3, 2))
    motion = np.array([[3.0, 4.0], [0.0, 1.0], [0.0, 2.0]])
    assert mm_dist(text, motion) == pytest.approx((5 + 1 + 2) / 3)
    corners = np.array([[0.0, 0.0], [1.0, 0.0]] * 200)  # half the rows at each of two points 1 apart
    assert 0.3 < diversity(corners, np.random.default_rng(0)) < 0.7
    with pytest.raises(ValueError, match="300 pairs"):
        diversity(np.zeros((10, 2)), np.random.default_rng(0))
    groups = np.zeros((4, 12, 2))
    groups[:, ::2, 0] = 2.0  # each sentence's generations alternate between two points 2 apart
    assert 0.0 < multimodality(groups, np.random.default_rng(0)) < 2.0
    assert multimodality(np.zeros((4, 12, 2)), np.random.default_rng(0)) == 0.0
    with pytest.raises(ValueError, match="10 pairs"):
        multimodality(np.zeros((4, 5, 2)), np.random.default_rng(0))


def test_repeats_give_the_mean_and_a_95_percent_interval():
    values = iter([1.0, 3.0])
    estimate = repeated(lambda rng: next(values), times=2)
    assert estimate == Estimate(2.0, pytest.approx(1.96 * 1.0 / np.sqrt(2)))
    with pytest.raises(ValueError, match="at least once"):
        repeated(lambda rng: 0.0, times=0)


def test_a_protocol_row_has_the_papers_columns():
    rng = np.random.default_rng(0)
    motion = rng.normal(size=(64, 6))
    row = protocol_row(motion + 0.01, motion, motion, groups=rng.normal(size=(5, 12, 6)), times=3)
    assert set(row) == {"top1", "top2", "top3", "fid", "mm_dist", "diversity", "multimodality"}
    assert row["top1"]["mean"] == 1.0 and row["fid"]["mean"] == pytest.approx(0.0, abs=1e-6)
    assert all(set(v) == {"mean", "interval"} for v in row.values())
