"""The describer's context told the step head's kinds (models/kind_context.py, model.net.step_kind_context)."""

import pytest
import torch

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.kind_context import KindContext, mean_kinds
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage


def test_the_mean_kinds_are_the_softmax_averaged_over_real_frames_only():
    logits = torch.tensor([[[0.0, 0.0], [2.0, 0.0], [50.0, -50.0]], [[0.0, 3.0], [0.0, 0.0], [0.0, 0.0]]])
    mask = torch.tensor([[True, True, False], [True, False, False]])
    p, q = torch.sigmoid(torch.tensor(2.0)).item(), torch.sigmoid(torch.tensor(3.0)).item()
    expected = torch.tensor([[(0.5 + p) / 2, (0.5 + 1 - p) / 2], [1 - q, q]])
    assert torch.allclose(mean_kinds(logits, mask), expected)


def test_an_untrained_projection_leaves_the_context_and_a_trained_one_adds_w_p():
    torch.manual_seed(0)
    context, outputs = torch.randn(2, 4), torch.randn(2, 5, 3 + 1)  # kinds and a start logit
    mask = torch.ones(2, 5, dtype=torch.bool)
    told = KindContext(3, 4)
    assert torch.equal(told(context, outputs, mask), context)
    with torch.no_grad():
        told.weight.copy_(torch.arange(12.0).view(4, 3))
        told.bias.fill_(1.0)
    expected = context + mean_kinds(outputs[..., :3], mask) @ told.weight.t() + 1.0
    assert torch.allclose(told(context, outputs, mask), expected)


def test_the_words_loss_teaches_the_projection_and_never_the_head():
    torch.manual_seed(0)
    cfg = M2LConfig(vocab_size=9, attention=True, step_head=True, step_head_target="kinds_starts",
                    step_head_input="both", step_kinds=3, step_kind_context=True)  # fmt: skip
    model = MotionToLanguage(cfg)
    with torch.no_grad():
        model.kind_context.weight.normal_()
    motion, lengths, words = torch.randn(2, 12, 45), torch.tensor([12, 8]), torch.randint(0, 9, (2, 5))
    logits, head = model.teacher_forced(motion, lengths, words)
    assert head.shape == (2, 12, 4)
    logits.sum().backward()
    assert model.kind_context.weight.grad.abs().sum() > 0
    assert all(p.grad is None for p in model.step_head.parameters())
    model.eval()
    with torch.no_grad():
        before = model.initial_state(motion, lengths).context_proj.clone()
        model.step_head.out.bias[:3] += torch.tensor([5.0, 0.0, -5.0])  # the head reads other kinds
        assert not torch.allclose(model.initial_state(motion, lengths).context_proj, before)


def test_making_it_draws_nothing_from_the_random_stream():
    cfg = dict(vocab_size=9, attention=True, step_head=True, step_head_target="kinds_starts", step_kinds=3)
    torch.manual_seed(0)
    plain = MotionToLanguage(M2LConfig(**cfg)).state_dict()
    torch.manual_seed(0)
    told = MotionToLanguage(M2LConfig(**cfg, step_kind_context=True)).state_dict()
    assert set(told) - set(plain) == {"kind_context.weight", "kind_context.bias"}
    assert all(torch.equal(plain[k], told[k]) for k in plain)


@pytest.mark.parametrize("head", [{}, {"step_head": True, "step_head_target": "starts"}])
def test_it_needs_a_head_that_reads_kinds(head):
    with pytest.raises(ConfigError, match="step_kind_context needs model.net.step_head"):
        M2LConfig(vocab_size=9, step_kinds=3, step_kind_context=True, **head)


def test_the_balanced_loss_needs_a_kind_head_where_there_is_a_head():
    with pytest.raises(ConfigError, match="step_kind_balance needs model.net.step_head"):
        M2LConfig(vocab_size=9, step_head=True, step_head_target="starts", step_kind_balance=True)
    assert M2LConfig(vocab_size=9, step_kind_balance=True).step_kind_balance  # no head: unused, as the conf's default


def test_decoding_runs_the_head_only_where_the_context_reads_it():
    cfg = dict(vocab_size=9, attention=True, step_head=True, step_head_target="kinds_starts", step_kinds=3)
    motion, lengths = torch.randn(2, 6, 45), torch.tensor([6, 4])
    for told in (False, True):
        model = MotionToLanguage(M2LConfig(**cfg, step_kind_context=told)).eval()
        calls = []
        model.step_head.register_forward_hook(lambda *_, seen=calls: seen.append(1))
        with torch.no_grad():
            model.initial_state(motion, lengths)
        assert len(calls) == int(told)
