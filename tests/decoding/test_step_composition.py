"""Motions of several steps joined from one motion per clause (decoding/step_composition.py)."""

import pytest
import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, Vocabulary
from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult
from m2l_l2m.decoding.step_composition import (
    compose_steps,
    cross_fade,
    frame_speed,
    join_pieces,
    sentence_clauses,
    settle,
    shorten_holds,
    still_runs,
    with_rows,
)
from m2l_l2m.errors import ConfigError


def test_cross_fade_mixes_the_overlap_linearly():
    first = torch.zeros(4, 1)
    second = torch.full((3, 1), 3.0)
    joined = cross_fade(first, second, blend=2)
    assert joined.squeeze(1).tolist() == pytest.approx([0.0, 0.0, 1.0, 2.0, 3.0])
    assert cross_fade(first, second, blend=0).shape[0] == 7
    assert cross_fade(first, torch.ones(1, 1), blend=3).shape[0] == 5  # no frame of a one-frame motion is mixed


def test_settle_starts_where_the_first_was_going_and_fades_the_offset_out():
    first = torch.tensor([[0.0], [1.0], [2.0]])
    second = torch.full((5, 1), 10.0)
    joined = settle(first, second, frames=4).squeeze(1).tolist()
    # 3 = 2 + its last change of 1; then the offset of -7 fades by a half cosine over 4 frames
    fading = [10.0 - 3.5 * (1 + 2**-0.5), 6.5, 10.0 - 3.5 * (1 - 2**-0.5)]
    assert joined == pytest.approx([0.0, 1.0, 2.0, 3.0, *fading, 10.0])
    assert settle(first, second, frames=0).squeeze(1).tolist() == [0.0, 1.0, 2.0] + [10.0] * 5
    assert settle(first[:1], second, frames=2).squeeze(1).tolist() == pytest.approx([0.0, 0.0, 5.0, 10.0, 10.0, 10.0])


def _clauses(lengths: list[list[int]], frames: int = 6, features: int = 2) -> SampledBeamResult:
    c, w = len(lengths), len(lengths[0])
    motion = torch.zeros(c, w, frames, features + 1)
    for i in range(c):
        motion[i, :, :, :-1] = float(i + 1)
    return SampledBeamResult(
        frames=motion,
        lengths=torch.tensor(lengths),
        scores=-torch.arange(c * w, dtype=torch.float).reshape(c, w),
        finished=torch.ones(c, w, dtype=torch.bool),
    )


def test_compose_steps_joins_each_sentences_clauses_rank_by_rank():
    clauses = _clauses([[4, 3], [5, 2], [6, 6]])
    joined = compose_steps(clauses, owners=[0, 0, 1], sentences=2, blend=1)
    assert joined.frames.shape == (2, 2, 8, 3)
    assert joined.lengths.tolist() == [[8, 4], [6, 6]]
    assert joined.scores.tolist() == [[-2.0, -4.0], [-4.0, -5.0]]
    row = joined.frames[0, 0]
    assert row[:3, 0].tolist() == [1.0, 1.0, 1.0]
    assert row[3, 0].item() == pytest.approx(1.5)  # the one blended frame
    assert row[4:8, 0].tolist() == [2.0, 2.0, 2.0, 2.0]
    assert row[:8, -1].tolist() == [1.0] * 8  # active flag over the joined motion
    assert joined.frames[0, 1, 4:].abs().sum().item() == 0.0  # zeros after the end
    assert joined.joins == [[[3], [2]], [[], []]]  # the middle of each one-frame cross-fade; none alone


def test_compose_steps_cuts_the_rests_where_two_steps_meet():
    clauses = _clauses([[10], [10], [10]], frames=10)
    rests = torch.tensor([[0.2, 0.3], [0.1, 0.25], [0.4, 0.5]])
    joined = compose_steps(clauses, owners=[0, 0, 0], sentences=1, blend=0, rests=rests)
    # the first keeps its start, the last its end: 7 + (10 - 1 - 2) + (10 - 4) frames
    assert joined.lengths.tolist() == [[20]]
    values = joined.frames[0, 0, :20, 0].tolist()
    assert values == [1.0] * 7 + [2.0] * 7 + [3.0] * 6


def test_frame_speed_is_the_largest_change_to_the_next_frame_over_three_frames():
    frames = torch.zeros(6, 2)
    frames[3:, 0] = 3.0  # one jump of 3 in one of two features, between frames 2 and 3
    frames[4:, 1] = -1.5  # and of 1.5 in the other, between frames 3 and 4
    assert frame_speed(frames).tolist() == pytest.approx([0.0, 1.0, 1.5, 1.5, 0.5, 0.0])
    assert frame_speed(torch.zeros(1, 2)).tolist() == [0.0]


def _standing_ends(before: int, moving: int, after: int, value: float) -> torch.Tensor:
    """[before + moving + after] frames of one feature: still, then rising by 1 a frame, then still."""
    ramp = torch.arange(1, moving + 1, dtype=torch.float)
    return torch.cat([torch.zeros(before), ramp, torch.full((after,), float(moving))]) + value


def test_compose_steps_cuts_the_still_frames_where_two_steps_meet_only():
    clauses = _clauses([[10], [10]], frames=10, features=1)
    clauses.frames[0, 0, :, 0] = _standing_ends(3, 4, 3, 0.0)
    clauses.frames[1, 0, :, 0] = _standing_ends(3, 4, 3, 100.0)
    kept = compose_steps(clauses, owners=[0, 0], sentences=1, blend=0)
    assert kept.lengths.tolist() == [[20]]
    cut = compose_steps(clauses, owners=[0, 0], sentences=1, blend=0, still=0.2)
    # the first keeps its still start, the second its still end; where they meet each keeps the
    # one still frame whose 3-frame mean speed still reaches 0.2 (a third of the ramp's 1 a frame)
    values = cut.frames[0, 0, : int(cut.lengths[0, 0]), 0].tolist()
    assert values == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0] + [100.0, 100.0, 101.0, 102.0, 103.0] + [104.0] * 4


def test_compose_steps_keeps_a_frame_of_a_step_that_never_moves():
    clauses = _clauses([[5], [5]], frames=5, features=1)
    joined = compose_steps(clauses, owners=[0, 0], sentences=1, blend=0, still=0.1)
    assert joined.lengths.tolist() == [[2]]  # both all still: one frame of each
    assert joined.frames[0, 0, :2, 0].tolist() == [1.0, 2.0]


def test_compose_steps_refuses_a_sentence_without_clauses():
    with pytest.raises(ValueError, match="without one"):
        compose_steps(_clauses([[3], [3]]), owners=[0, 0], sentences=2, blend=1)
    with pytest.raises(ValueError, match="owners"):
        compose_steps(_clauses([[3], [3]]), owners=[0], sentences=1, blend=1)
    with pytest.raises(ValueError, match="join must be one of .*'mix'"):
        compose_steps(_clauses([[3], [3]]), owners=[0, 0], sentences=1, blend=1, join="mix")
    with pytest.raises(ValueError, match="join must be one of"):
        join_pieces([torch.zeros(3, 1), torch.zeros(3, 1)], blend=1, join="mix")


def test_compose_steps_settles_each_step_onto_the_last_when_asked():
    clauses = _clauses([[4], [4]], frames=4)
    joined = compose_steps(clauses, owners=[0, 0], sentences=1, blend=2, join="settle")
    assert joined.lengths.tolist() == [[8]]  # no frame shared, unlike a cross-fade
    assert joined.joins == [[[4]]]
    assert joined.frames[0, 0, :8, 0].tolist() == pytest.approx([1.0, 1.0, 1.0, 1.0, 1.0, 1.5, 2.0, 2.0])


def test_sentence_clauses_encodes_each_clause_as_a_sentence():
    vocab = Vocabulary(["PAD", "SOS", "EOS", "UNK", "a", "man", "walks", "and", "then", "turns"])
    sentences = [["a", "man", "walks", "and", "then", "turns"], ["a", "man", "turns"]]
    encoded = [vocab.encode(s) for s in sentences]
    words = torch.full((2, 8), PAD_ID)
    for i, ids in enumerate(encoded):
        words[i, : len(ids)] = torch.tensor(ids)
    (ids, lengths), owners = sentence_clauses(vocab, words, torch.tensor([8, 5]), frozenset())
    assert owners == [0, 0, 1]
    assert lengths.tolist() == [5, 5, 5]
    assert ids[0].tolist() == [SOS_ID, 4, 5, 6, EOS_ID]
    assert ids[1].tolist() == [SOS_ID, 4, 5, 9, EOS_ID]


def test_with_rows_replaces_the_sentences_of_several_clauses_only():
    base = _clauses([[2, 2], [3, 1], [2, 2]], frames=3)
    joined = _clauses([[5, 4]], frames=5)
    joined.joins = [[[3], [2]]]
    out = with_rows(base, [1], joined)
    assert out.joins == [[[], []], [[3], [2]], [[], []]]
    assert out.frames.shape == (3, 2, 5, 3)
    assert torch.equal(out.frames[0, :, :3], base.frames[0])
    assert torch.equal(out.frames[1], joined.frames[0])
    assert out.lengths.tolist() == [[2, 2], [5, 4], [2, 2]]
    assert out.scores[1].tolist() == joined.scores[0].tolist()


def _held_ramp() -> torch.Tensor:
    """[16, 1]: a ramp of 1 a frame, a hold drifting 0.04 a frame over frames 3-11, a ramp again."""
    hold = [3.0 + 0.04 * i for i in range(9)]
    return torch.tensor([0.0, 1.0, 2.0, *hold, 4.5, 5.5, 6.5, 7.5])[:, None]


def test_still_runs_are_the_slow_runs_that_touch_neither_end():
    speed = torch.tensor([0.0, 0.0, 1.0, 0.1, 0.1, 1.0, 0.1])
    assert still_runs(speed, 0.5) == [(3, 5)]  # the runs at the two ends are rests, not holds
    assert still_runs(torch.zeros(4), 0.5) == []


def test_shorten_holds_resamples_a_long_hold_keeping_its_first_and_last_poses():
    frames = _held_ramp()
    assert still_runs(frame_speed(frames), 0.5) == [(3, 11)]  # frames 3-10 by their 3-frame speed
    shortened = shorten_holds(frames, 4, 0.5)[:, 0].tolist()
    # frames 3..10 (3.0 .. 3.28) resampled to 4 at 3, 5.33, 7.67, 10; frame 11 (3.32) on
    assert shortened == pytest.approx([0.0, 1.0, 2.0, 3.0, 3.0933, 3.1867, 3.28, 3.32, 4.5, 5.5, 6.5, 7.5], abs=1e-4)
    assert torch.equal(shorten_holds(frames, 8, 0.5), frames)  # a hold no longer than 8 frames is kept
    assert torch.equal(shorten_holds(frames, 0, 0.5), frames)  # 0: off


def test_compose_steps_shortens_each_steps_holds_when_asked():
    clauses = _clauses([[16], [16]], frames=16, features=1)
    clauses.frames[0, 0, :, 0] = _held_ramp()[:, 0]
    clauses.frames[1, 0, :, 0] = _held_ramp()[:, 0] + 10.0
    assert compose_steps(clauses, owners=[0, 0], sentences=1, blend=0).lengths.tolist() == [[32]]
    joined = compose_steps(clauses, owners=[0, 0], sentences=1, blend=0, hold=4, hold_speed=0.5)
    assert joined.lengths.tolist() == [[24]]  # four frames fewer in each step
    assert joined.joins == [[[12]]]


def test_the_hold_settings_are_checked():
    assert (TokenGenerationConfig().step_hold, TokenGenerationConfig().step_hold_speed) == (2, 0.23)
    with pytest.raises(ConfigError, match="step_hold"):
        TokenGenerationConfig(step_hold=-1)
    with pytest.raises(ConfigError, match="step_hold_speed"):
        TokenGenerationConfig(step_hold_speed=0.0)
