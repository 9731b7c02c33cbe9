"""Attention of motion to language (model.net.attention): masking, step-by-step = teacher forcing,
batched beam search = per-example search, and the parameter report."""

from __future__ import annotations

import pytest
import torch
from oracles import beam_search_reference

from m2l_l2m.data.text import EOS_ID
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import beam_describe
from m2l_l2m.models.attention import Attention, length_mask
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.models.m2l_parameters import parameter_report

KINDS = ["luong", "bahdanau"]


@pytest.mark.parametrize("kind", KINDS)
def test_padded_memory_steps_change_nothing_and_get_no_weight(kind: str) -> None:
    torch.manual_seed(0)
    attention = Attention(6, 8, kind)
    memory, lengths = torch.randn(2, 5, 8), torch.tensor([3, 5])
    mask = length_mask(lengths, 5)
    query = torch.randn(2, 4, 6)
    context, weights = attention(query, attention.keys(memory), memory, mask)
    assert context.shape == (2, 4, 8) and weights.shape == (2, 4, 5)
    assert torch.all(weights[0, :, 3:] == 0) and torch.allclose(weights.sum(-1), torch.ones(2, 4))
    changed = memory.clone()
    changed[0, 3:] = 1e3 * torch.randn(2, 8)
    again, _ = attention(query, attention.keys(changed), changed, mask)
    torch.testing.assert_close(again, context)
    one, one_weights = attention(query[:, 1], attention.keys(memory), memory, mask)  # a single decoding step
    torch.testing.assert_close(one, context[:, 1])
    torch.testing.assert_close(one_weights, weights[:, 1])
    with pytest.raises(ValueError, match="attention kind"):
        Attention(6, 8, "dot-product-ish")


def _model(kind: str, seed: int = 0, vocab: int = 20, input_feeding: bool = False,
           coverage: bool = False) -> MotionToLanguage:  # fmt: skip
    torch.manual_seed(seed)
    cfg = M2LConfig(vocab_size=vocab, encoder_units=8, decoder_units=16, embedding_size=8, attention=True,
                    attention_kind=kind, input_feeding=input_feeding, coverage=coverage)  # fmt: skip
    model = MotionToLanguage(cfg).eval()
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += 1.5  # so that hypotheses end inside max_length
    return model


VARIANTS = [(False, False), (True, False), (False, True), (True, True)]  # (input feeding, coverage)


@pytest.mark.parametrize("feeding, coverage", VARIANTS)
@pytest.mark.parametrize("kind", KINDS)
def test_motion_padding_changes_no_logit_and_steps_equal_teacher_forcing(kind: str, feeding: bool,
                                                                          coverage: bool) -> None:  # fmt: skip
    model = _model(kind, input_feeding=feeding, coverage=coverage)
    motion, lengths = torch.randn(3, 7, 45), torch.tensor([7, 4, 2])
    words = torch.randint(4, 20, (3, 5))
    full = torch.log_softmax(model(motion, lengths, words), -1)
    padded = motion.clone()
    padded[1, 4:], padded[2, 2:] = 99.0, -99.0
    torch.testing.assert_close(torch.log_softmax(model(padded, lengths, words), -1), full)
    state = model.initial_state(motion, lengths)
    for t in range(5):
        lp, state = model.step(words[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("feeding, coverage", VARIANTS)
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_batched_beam_search_with_attention_equals_per_example(kind: str, seed: int, feeding: bool,
                                                                coverage: bool) -> None:  # fmt: skip
    model = _model(kind, seed, vocab=12, input_feeding=feeding, coverage=coverage)
    g = torch.Generator().manual_seed(seed)
    lengths = torch.randint(2, 9, (4,), generator=g)
    motion = torch.randn(4, int(lengths.max()), 45, generator=g)
    cfg = DescriptionConfig(width=4, max_length=8)
    a = beam_describe(model, motion, lengths, cfg)
    b = beam_describe(model, motion, lengths, cfg, search=beam_search_reference)
    assert torch.equal(a.tokens, b.tokens) and torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-5, rtol=1e-5)


def test_parameter_report_lists_the_attention() -> None:
    plain = parameter_report(MotionToLanguage(M2LConfig(vocab_size=1344)))
    luong = parameter_report(MotionToLanguage(M2LConfig(vocab_size=1344, attention=True)))
    additive = parameter_report(MotionToLanguage(M2LConfig(vocab_size=1344, attention=True, attention_kind="bahdanau")))
    assert "attention" not in plain
    assert luong["attention"] == 128 * 128  # W: context (2 x 64) -> decoder units (128)
    assert additive["attention"] == 128 * 128 + (128 * 128 + 128) + 128  # W_m, W_q and its bias, v
    assert luong["output"] == plain["output"] + 128 * 1344  # the output layer also reads the attended context
    assert luong["total"] == plain["total"] + luong["attention"] + 128 * 1344
    with pytest.raises(ValueError, match="attention_kind"):
        M2LConfig(vocab_size=10, attention=True, attention_kind="cosine")


def test_input_feeding_reads_the_step_befores_attended_outputs() -> None:
    model = _model("luong", input_feeding=True)
    motion, lengths = torch.randn(2, 6, 45), torch.tensor([6, 4])
    words = torch.randint(4, 20, (2, 4))
    logits = model(motion, lengths, words)
    weights = model.attention_weights(motion, lengths, words)
    assert weights.shape == (2, 4, 6) and torch.all(weights[1, :, 4:] == 0)
    torch.testing.assert_close(weights.sum(-1), torch.ones(2, 4))
    fed_start = 8 + 16  # embedding, context: then the fed vector (16 = 2 x 8 encoder units)
    with torch.no_grad():
        model.decoder.layers[0].weight_ih_l0[:, fed_start : fed_start + 16] += 1.0
    changed = model(motion, lengths, words)
    torch.testing.assert_close(changed[:, 0], logits[:, 0])  # step 0 reads zeros
    assert not torch.allclose(changed[:, 1:], logits[:, 1:])
    plain = parameter_report(MotionToLanguage(M2LConfig(vocab_size=30, attention=True)))
    fed = parameter_report(MotionToLanguage(M2LConfig(vocab_size=30, attention=True, input_feeding=True)))
    assert fed["total"] == plain["total"] + 2 * 3 * 128 * 128  # both layers read the 128 attended outputs
    with pytest.raises(ValueError, match="input_feeding needs model.net.attention"):
        M2LConfig(vocab_size=10, input_feeding=True)


def test_coverage_tells_a_look_at_new_frames_from_a_look_at_described_ones() -> None:
    from math import exp

    from m2l_l2m.models.coverage import coverage_features, coverage_step

    mask = torch.tensor([[True, True, True, True]])
    weights = torch.tensor([[[0.5, 0.5, 0.0, 0.0], [0.5, 0.5, 0.0, 0.0], [0.0, 0.0, 0.5, 0.5]]])  # [1, 3, 4]
    features = coverage_features(weights, mask)
    # a frame covered by 1 - exp(-C * 4); overlap: the current weights on covered frames; remaining:
    # the mean uncovered share after the word. The first look, the same frames again, then new frames:
    expected = torch.tensor([[0.0, (2 * exp(-2) + 2) / 4], [1 - exp(-2), (2 * exp(-4) + 2) / 4],
                             [0.0, (2 * exp(-4) + 2 * exp(-2)) / 4]])  # fmt: skip
    torch.testing.assert_close(features[0], expected)
    total = torch.zeros(1, 4)
    for t in range(3):  # one word at a time gives what teacher forcing gives
        step, total = coverage_step(weights[:, t], total, mask)
        torch.testing.assert_close(step, features[:, t])
    padded = coverage_features(torch.tensor([[[0.5, 0.5, 0.0]]]), torch.tensor([[True, True, False]]))
    torch.testing.assert_close(padded[0, 0], torch.tensor([0.0, exp(-1)]))  # two real frames
    with pytest.raises(ValueError, match="coverage needs model.net.attention"):
        M2LConfig(vocab_size=10, coverage=True)
