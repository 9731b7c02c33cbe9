"""The text-motion evaluator's encoders and contrastive loss."""

from __future__ import annotations

import pytest
import torch

from m2l_l2m.lit.evaluator_module import same_motion_mask
from m2l_l2m.models.evaluator import EvaluatorConfig, TextMotionEvaluator, normalized


def _model(**sizes) -> TextMotionEvaluator:
    torch.manual_seed(0)
    cfg = EvaluatorConfig(vocab_size=20, motion_features=5, word_size=8, text_units=8, conv_channels=8,
                          motion_units=8, embedding=6, dropout=0.0, **sizes)  # fmt: skip
    return TextMotionEvaluator(cfg).eval()


def test_both_encoders_map_padded_batches_to_one_embedding_size():
    model = _model()
    words = torch.tensor([[1, 5, 6, 2, 0], [1, 7, 2, 0, 0]])
    motion = torch.randn(2, 13, 5)
    assert model.text(words, torch.tensor([4, 3])).shape == (2, 6)
    assert model.motion(motion, torch.tensor([13, 9])).shape == (2, 6)
    assert model.motion(torch.randn(1, 2, 5), torch.tensor([2])).shape == (1, 6)  # shorter than the strides


def test_padding_does_not_change_an_embedding():
    model = _model()
    motion = torch.randn(1, 12, 5)
    padded = torch.cat([motion, torch.zeros(1, 8, 5)], dim=1)
    alone = model.motion(motion, torch.tensor([12]))
    assert torch.allclose(alone, model.motion(padded, torch.tensor([12])), atol=1e-5)
    words = torch.tensor([[1, 5, 2]])
    assert torch.allclose(model.text(words, torch.tensor([3])),
                          model.text(torch.tensor([[1, 5, 2, 0, 0]]), torch.tensor([3])), atol=1e-6)  # fmt: skip


def test_the_loss_is_low_for_matched_pairs_and_ignores_a_motions_other_annotations():
    model = _model()
    e = normalized(torch.eye(4, 6))
    matched = model.loss(e * 10, e * 10)
    assert matched < 0.01
    swapped = model.loss(e, e[[1, 0, 2, 3]])
    assert swapped > 1.0
    same = same_motion_mask(["a", "a", "b", "c"])
    assert same.tolist()[0] == [True, True, False, False] and same.diagonal().all()
    # rows 0 and 1 are two annotations of one motion: matching either motion is not a mistake
    assert model.loss(e, e[[1, 0, 2, 3]], same) < swapped


def test_bad_sizes_are_refused_naming_the_key():
    with pytest.raises(ValueError, match="model.net.embedding"):
        EvaluatorConfig(vocab_size=5, motion_features=3, embedding=0)
    with pytest.raises(ValueError, match="model.net.temperature"):
        EvaluatorConfig(vocab_size=5, motion_features=3, temperature=0.0)


def test_the_text_encoder_reads_pretrained_vectors_when_given_them():
    from m2l_l2m.models.word_embedding import PretrainedWordEmbedding, WordTable

    table = WordTable(torch.randn(20, 3), torch.arange(20) >= 4, trained=12)
    torch.manual_seed(0)
    cfg = EvaluatorConfig(vocab_size=20, motion_features=5, word_size=8, text_units=8, conv_channels=8,
                          motion_units=8, embedding=6, dropout=0.0, word_vectors="glove-6b-50d")  # fmt: skip
    model = TextMotionEvaluator(cfg, table).eval()
    assert isinstance(model.text.embed, PretrainedWordEmbedding)
    assert model.text(torch.tensor([[1, 15, 2]]), torch.tensor([3])).shape == (1, 6)  # id 15: a vector-only word
    with pytest.raises(ValueError, match="come together"):
        TextMotionEvaluator(cfg)
