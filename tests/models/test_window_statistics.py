"""Each frame's window statistics for the describer's step head (models/window_statistics.py)."""

import numpy as np
import pytest
import torch

from m2l_l2m.models.step_kinds_starts import KindStartHead
from m2l_l2m.models.window_statistics import window_statistics


def test_the_statistics_of_a_small_case_by_hand():
    x = torch.tensor([[[0.0, 10.0], [2.0, 10.0], [6.0, 10.0], [6.0, 13.0]]])
    out = window_statistics(x, torch.tensor([4]), window=3)
    assert out.shape == (1, 4, 8)
    # frame 0 reads frames 0, 0, 1 (the start repeated): mean 2/3, mean |change| (0 + 2) / 2, range 2
    assert out[0, 0, [0, 4, 6]].tolist() == pytest.approx([2 / 3, 1.0, 2.0])
    # frame 2 reads 2, 6, 6: std of feature 0, and feature 1's 10, 10, 13
    assert out[0, 2, 2].item() == pytest.approx(np.std([2.0, 6.0, 6.0]))
    assert out[0, 2, [1, 7]].tolist() == pytest.approx([11.0, 3.0])


def test_a_padded_motion_reads_its_own_frames_only():
    torch.manual_seed(0)
    short = torch.randn(1, 5, 3)
    padded = torch.cat([short, torch.full((1, 4, 3), 99.0)], dim=1)
    alone = window_statistics(short, torch.tensor([5]), window=5)
    assert torch.allclose(window_statistics(padded, torch.tensor([5]), window=5)[:, :5], alone)


def test_an_even_window_is_refused():
    with pytest.raises(ValueError, match="odd number of frames"):
        window_statistics(torch.zeros(1, 4, 2), torch.tensor([4]), window=4)


def test_a_head_reading_windows_reads_the_statistics_beside_both():
    torch.manual_seed(0)
    head = KindStartHead(8, 5, "windows", motion_features=3, units=4)
    assert head.hidden.in_features == 8 + 2 * 4 + 4 * 3
    motion, lengths, values = torch.randn(2, 12, 3), torch.tensor([12, 7]), torch.randn(2, 12, 8)
    assert head(values, motion, lengths).shape == (2, 12, 6)
    with torch.no_grad():
        head.hidden.weight[:, : 8 + 8] = 0.0  # only the statistics are read now
    moved = motion.clone()
    moved[0, 6] += 5.0
    changed = (head(values, moved, lengths) - head(values, motion, lengths)).abs().sum(-1)[0]
    assert changed[1:12].gt(0).all() and changed[0] == 0  # frames 1-11 see frame 6 in their 11 frames
