"""Where a motion's next step starts (models/step_boundaries.py): the head, its loss, the cuts."""

import pytest
import torch

from m2l_l2m.models.step_boundaries import StepStartHead, step_cuts, step_start_loss, widened


def test_widened_spreads_each_start_over_its_neighbours():
    starts = torch.tensor([[0.0, 0, 0, 1, 0, 0, 0, 0, 1]])
    assert widened(starts, 1).tolist() == [[0.0, 0, 1, 1, 1, 0, 0, 1, 1]]
    assert torch.equal(widened(starts, 0), starts)


def test_step_cuts_take_each_run_s_peak_and_keep_pieces_long_enough():
    p = torch.zeros(40)
    p[10:13] = torch.tensor([0.6, 0.9, 0.7])
    p[14] = 0.8  # too close to the stronger cut at 11: dropped
    p[30] = 0.55
    assert step_cuts(p) == [11, 30]
    assert step_cuts(p, threshold=0.85) == [11]
    assert step_cuts(p, shortest=12) == [14]  # 11 leaves a first piece of 11 frames, 30 a last of 10
    assert step_cuts(torch.zeros(20)) == []


def test_the_loss_weights_starts_and_ignores_padding():
    logits = torch.zeros(1, 6)
    starts = torch.tensor([[0.0, 0, 1, 0, 0, 0]])
    mask = torch.tensor([[True] * 6])
    # every frame at logit 0 loses log 2, whatever its weight
    assert step_start_loss(logits, starts, mask).item() == pytest.approx(torch.log(torch.tensor(2.0)).item())
    confident = torch.tensor([[-9.0, 9, 9, 9, -9, 9]])
    padded = torch.tensor([[True] * 5 + [False]])
    assert step_start_loss(confident, starts, padded).item() < 1e-3  # the padded frame's error is not counted


def test_the_head_gives_a_logit_per_frame_from_the_encoder_or_from_the_frames():
    lengths = torch.tensor([7, 4, 2])
    assert StepStartHead(8)(torch.zeros(3, 7, 8), torch.zeros(3, 7, 5), lengths).shape == (3, 7)
    own = StepStartHead(8, "frames", motion_features=5, units=4)
    assert own(torch.zeros(3, 7, 8), torch.randn(3, 7, 5), lengths).shape == (3, 7)
    with pytest.raises(ValueError, match="step_head_input"):
        StepStartHead(8, "words")


def test_head_cuts_cut_each_motion_within_its_length():
    from m2l_l2m.models.step_heads import head_cuts

    class Encoder(torch.nn.Module):
        def encode(self, motion, lengths):
            return None, motion, None

    class Head(StepStartHead):
        def forward(self, values, motion, lengths):
            return values[..., 0]

    logits = torch.full((2, 30, 1), -9.0)
    logits[0, 12, 0] = logits[1, 25, 0] = 9.0  # the second's start lies after its end: not read
    assert head_cuts(Encoder(), Head(4), logits, torch.tensor([30, 20])) == [[12], []]
