import numpy as np
import pytest
import torch

from m2l_l2m.data.motion import NormStats, downsample, downsampled_length, pad_motions, pad_words


@pytest.mark.parametrize("frames", [378, 10, 9, 1, 2999])
def test_ten_offsets_cover_every_frame_exactly_once(frames: int):
    joints = np.arange(frames, dtype=np.float32)[:, None]
    pieces = [downsample(joints, 10, o) for o in range(10)]
    covered = np.sort(np.concatenate(pieces)[:, 0])
    np.testing.assert_array_equal(covered, np.arange(frames))
    assert [len(p) for p in pieces] == [downsampled_length(frames, 10, o) for o in range(10)]


def test_downsampling_takes_every_tenth_frame_from_the_offset():
    joints = np.arange(25, dtype=np.float32)[:, None]
    assert downsample(joints, 10, 3)[:, 0].tolist() == [3, 13, 23]
    with pytest.raises(ValueError, match="offset"):
        downsample(joints, 10, 10)


def test_30_second_motion_gives_300_steps():
    assert downsampled_length(2999, 10, 0) == 300


def test_norm_stats_zscore_and_invert():
    a = np.array([[0.0, 1.0], [2.0, 1.0]], np.float32)
    b = np.array([[4.0, 1.0]], np.float32)
    stats = NormStats.fit([a, b])
    np.testing.assert_allclose(stats.mean, [2.0, 1.0])
    np.testing.assert_allclose(stats.std, [np.sqrt(8 / 3), 1e-4], rtol=1e-6)  # constant joint floored
    z = stats.normalize(np.concatenate([a, b]))
    np.testing.assert_allclose(z.mean(0), [0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(stats.denormalize(z), np.concatenate([a, b]), atol=1e-6)
    back = stats.denormalize(torch.from_numpy(z))
    assert isinstance(back, torch.Tensor)
    assert NormStats.from_dict(stats.to_dict()).mean.tolist() == stats.mean.tolist()


def test_padding_appends_the_active_flag_and_keeps_lengths():
    motion, lengths = pad_motions([torch.ones(3, 2), torch.full((1, 2), 2.0)])
    assert motion.shape == (2, 3, 3)
    assert lengths.tolist() == [3, 1]
    assert motion[0, :, 2].tolist() == [1, 1, 1]
    assert motion[1, :, 2].tolist() == [1, 0, 0]
    assert motion[1, 1:].abs().sum() == 0
    padded, _ = pad_motions([torch.ones(3, 2)], pad_to=5)
    assert padded.shape == (1, 5, 3)
    with pytest.raises(ValueError, match="shorter than the longest"):
        pad_motions([torch.ones(3, 2)], pad_to=2)


def test_word_padding():
    words, lengths = pad_words([[1, 5, 2], [1, 2]])
    assert words.tolist() == [[1, 5, 2], [1, 2, 0]]
    assert lengths.tolist() == [3, 2]
