import pytest
import torch

from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.models.m2l_parameters import PAPER_PARAMETERS, parameter_report
from m2l_l2m.models.word_loss import masked_cross_entropy


def test_paper_size_parameter_counts():
    model = MotionToLanguage(M2LConfig(vocab_size=1344))
    report = parameter_report(model)
    assert report["embedding"] == 1344 * 64 == 86_016
    assert report["output"] == (2 * 128 + 1) * 1344 == 345_408
    # torch's second GRU bias is the only difference to the paper's (Keras) total
    assert report["second_gru_bias"] == 3 * (2 * 2 * 64 + 2 * 128) == 1_536
    assert report["total_keras_equivalent"] == PAPER_PARAMETERS["total"] == 843_456
    assert report["total"] == sum(p.numel() for p in model.parameters())


def test_shapes_and_context_ignores_padding():
    torch.manual_seed(0)
    model = MotionToLanguage(M2LConfig(vocab_size=30, encoder_units=8, decoder_units=16, embedding_size=8)).eval()
    motion = torch.randn(2, 7, 45)
    lengths = torch.tensor([7, 4])
    padded = motion.clone()
    padded[1, 4:] = 99.0  # whatever sits in the padding must not change anything
    c1 = model.encoder(motion, lengths)
    c2 = model.encoder(padded, lengths)
    assert c1.shape == (2, 16)
    torch.testing.assert_close(c1, c2)
    alone = model.encoder(motion[1:, :4], torch.tensor([4]))
    torch.testing.assert_close(c1[1:], alone)
    logits = model(motion, lengths, torch.randint(0, 30, (2, 5)))
    assert logits.shape == (2, 5, 30)


def test_step_by_step_decoding_equals_teacher_forcing():
    torch.manual_seed(1)
    model = MotionToLanguage(M2LConfig(vocab_size=20, encoder_units=8, decoder_units=16, embedding_size=8)).eval()
    motion, lengths = torch.randn(3, 6, 45), torch.tensor([6, 5, 2])
    words = torch.randint(4, 20, (3, 4))
    full = torch.log_softmax(model(motion, lengths, words), -1)
    state = model.initial_state(motion, lengths)
    for t in range(4):
        lp, state = model.step(words[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)


def test_masked_cross_entropy_ignores_padding():
    logits = torch.zeros(1, 3, 4)
    logits[0, 0, 2] = 10.0
    logits[0, 2] = torch.tensor([0.0, 50.0, 0.0, 0.0])  # a padded position, badly wrong
    targets = torch.tensor([[2, 1, 0]])
    loss = masked_cross_entropy(logits, targets, torch.tensor([2]))
    expected = (torch.nn.functional.cross_entropy(logits[0, :2], targets[0, :2], reduction="sum")) / 2
    assert loss.item() == pytest.approx(expected.item())
