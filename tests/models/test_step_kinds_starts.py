"""Both step heads together (models/step_kinds_starts.py) and the head factory (models/step_heads.py)."""

import torch

from m2l_l2m.models.m2l import M2LConfig
from m2l_l2m.models.step_boundaries import StepStartHead, step_start_loss
from m2l_l2m.models.step_heads import STEP_HEAD_TARGETS, build_step_head
from m2l_l2m.models.step_kinds import StepKindHead, step_kind_loss
from m2l_l2m.models.step_kinds_starts import KindStartHead


def test_the_head_gives_the_kinds_and_a_start_logit_per_frame():
    head = KindStartHead(8, 5)
    assert head(torch.zeros(2, 7, 8), torch.zeros(2, 7, 3), torch.tensor([7, 3])).shape == (2, 7, 6)
    own = KindStartHead(8, 5, "frames", motion_features=3, units=4)
    assert own(torch.zeros(2, 7, 8), torch.randn(2, 7, 3), torch.tensor([7, 3])).shape == (2, 7, 6)


def test_a_head_reading_both_reads_the_encoder_outputs_beside_its_own_frames():
    torch.manual_seed(0)
    both = KindStartHead(8, 5, "both", motion_features=3, units=4)
    assert both.hidden.in_features == 8 + 2 * 4
    motion, lengths = torch.randn(2, 7, 3), torch.tensor([7, 3])
    zeros, other = torch.zeros(2, 7, 8), torch.randn(2, 7, 8)
    assert not torch.allclose(both(zeros, motion, lengths), both(other, motion, lengths))  # the encoder's
    assert not torch.allclose(both(zeros, motion, lengths), both(zeros, motion.flip(1), lengths))  # its own


def test_its_loss_is_the_kinds_and_the_starts_losses_summed():
    torch.manual_seed(0)
    outputs = torch.randn(2, 9, 4)
    kinds = torch.randint(0, 3, (2, 9))
    kinds[1, 6:] = -1
    starts = torch.zeros(2, 9)
    starts[0, 4] = 1.0
    mask = torch.arange(9)[None] < torch.tensor([[9], [6]])
    expected = step_kind_loss(outputs[..., :3], kinds) + step_start_loss(outputs[..., 3], starts, mask)
    assert torch.allclose(KindStartHead(8, 3).loss(outputs, starts, kinds, mask), expected)


def test_a_start_logit_moves_a_change_of_kind_to_a_cut_or_out_of_one():
    head = KindStartHead(4, 2)
    kinds = torch.log(torch.tensor([[0.9, 0.1]] * 14 + [[0.3, 0.7]] * 12))  # kind 1 gains 12 x 0.85 nats
    no_start = torch.cat([kinds, torch.full((26, 1), -9.0)], dim=1)
    assert head.cuts(no_start) == []  # 10.2 nats less 20 and 9: not a step
    at_14 = no_start.clone()
    at_14[14, 2] = 12.0
    assert head.cuts(at_14) == [14]  # 10.2 + 12 pays the 20
    head.start_weight = 0.5
    assert head.cuts(at_14) == []


def test_the_factory_builds_each_target_and_refuses_the_rest():
    assert STEP_HEAD_TARGETS == ("starts", "kinds", "kinds_starts")
    cfg = M2LConfig(vocab_size=9, step_head=True, step_kinds=15)
    assert isinstance(build_step_head(cfg), StepStartHead)  # the dataclass default: older checkpoints
    assert build_step_head(M2LConfig(vocab_size=9)) is None
    for target, head_class in (("kinds", StepKindHead), ("kinds_starts", KindStartHead)):
        head = build_step_head(M2LConfig(vocab_size=9, step_head=True, step_head_target=target, step_kinds=15))
        assert type(head) is head_class  # the describer with each: tests/models/test_step_kinds.py
