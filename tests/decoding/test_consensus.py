"""The W sampled motions ordered by consensus: descriptions, the order, and the reordering."""

from __future__ import annotations

import pytest
import torch

from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.consensus import by_consensus, consensus_order, motion_descriptions
from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult
from m2l_l2m.errors import ConfigError


def test_descriptions_are_mean_std_and_seconds_over_real_frames_only():
    frames = torch.zeros(1, 1, 4, 1)
    frames[0, 0, :, 0] = torch.tensor([1.0, 3.0, 100.0, 100.0])  # the last two frames are padding
    described = motion_descriptions(frames, torch.tensor([[2]]))
    assert described.shape == (1, 1, 3)
    assert described[0, 0].tolist() == pytest.approx([2.0, 1.0, 0.2])


def test_the_motion_nearest_the_others_comes_first():
    # three motions hold still at 0, 0.1 and 5 (one feature, 3 frames each): the middle one is nearest
    # the others, the one at 5 farthest
    values = torch.tensor([0.0, 5.0, 0.1])
    frames = values.view(1, 3, 1, 1).expand(1, 3, 3, 1).clone()
    order = consensus_order(frames, torch.full((1, 3), 3))
    assert order.tolist() == [[2, 0, 1]]


def test_identical_motions_keep_their_order():
    frames = torch.ones(2, 4, 5, 3)
    assert consensus_order(frames, torch.full((2, 4), 5)).tolist() == [[0, 1, 2, 3]] * 2


def test_by_consensus_moves_scores_lengths_and_flags_with_their_motions():
    frames = torch.zeros(1, 3, 4, 2)  # one feature, the active flag last
    for w, value in enumerate((0.0, 5.0, 0.1)):
        frames[0, w, :3, 0] = value
        frames[0, w, :3, 1] = 1.0
    result = SampledBeamResult(frames=frames, lengths=torch.tensor([[3, 3, 3]]),
                               scores=torch.tensor([[-1.0, -2.0, -3.0]]),
                               finished=torch.tensor([[True, False, True]]))  # fmt: skip
    ranked = by_consensus(result)
    assert ranked.scores.tolist() == [[-3.0, -1.0, -2.0]]
    assert ranked.finished.tolist() == [[True, True, False]]
    assert ranked.frames[0, :, 0, 0].tolist() == pytest.approx([0.1, 0.0, 5.0])
    assert ranked.lengths.tolist() == [[3, 3, 3]]


def test_by_consensus_keeps_the_nearest_of_the_candidates_drawn():
    # four motions hold still at 0, 5, 0.1 and 0.2: the three near 0 are kept, nearest first
    values = torch.tensor([0.0, 5.0, 0.1, 0.2])
    frames = torch.cat([values.view(1, 4, 1, 1).expand(1, 4, 3, 1), torch.ones(1, 4, 3, 1)], dim=-1)
    result = SampledBeamResult(frames=frames, lengths=torch.full((1, 4), 3),
                               scores=torch.tensor([[-1.0, -2.0, -3.0, -4.0]]),
                               finished=torch.ones(1, 4, dtype=torch.bool))  # fmt: skip
    kept = by_consensus(result, keep=3)
    assert kept.frames.shape == (1, 3, 3, 2) and kept.lengths.shape == (1, 3)
    assert kept.scores.tolist() == [[-3.0, -4.0, -1.0]]
    assert kept.frames[0, :, 0, 0].tolist() == pytest.approx([0.1, 0.2, 0.0])
    for bad in (0, 5):
        with pytest.raises(ValueError, match="keep must be in 1..4"):
            by_consensus(result, keep=bad)


def test_candidates_need_the_consensus_and_at_least_the_width():
    assert TokenGenerationConfig(rank="consensus", candidates=20).candidates == 20
    assert TokenGenerationConfig().candidates == 0  # the W motions drawn are the W kept
    with pytest.raises(ConfigError, match="candidates .* needs rank=consensus"):
        TokenGenerationConfig(candidates=20)
    with pytest.raises(ConfigError, match="at least width"):
        TokenGenerationConfig(rank="consensus", candidates=3)
    with pytest.raises(ConfigError, match="candidates must be an integer"):
        TokenGenerationConfig(rank="consensus", candidates=-1)


def test_the_rank_setting_is_checked():
    assert TokenGenerationConfig().rank == "score"
    assert TokenGenerationConfig(rank="consensus").rank == "consensus"
    with pytest.raises(ConfigError, match="rank"):
        TokenGenerationConfig(rank="vote")
