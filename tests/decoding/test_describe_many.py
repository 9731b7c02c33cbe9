"""describe_many: motions batched by length and decoded side by side give what batch-by-batch decoding gives."""

import pytest
import torch

from m2l_l2m.data.motion import pad_motions
from m2l_l2m.data.text import EOS_ID, PAD_ID
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import beam_describe, describe_many, merge_beam_results
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage


def _model() -> MotionToLanguage:
    torch.manual_seed(0)
    model = MotionToLanguage(M2LConfig(vocab_size=14, encoder_units=8, decoder_units=16, embedding_size=8))
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += 0.5  # most hypotheses end, at different steps
    return model.eval()


def _motions(n: int = 37) -> list[torch.Tensor]:
    g = torch.Generator().manual_seed(1)
    return [torch.randn(int(t), 44, generator=g) for t in torch.randint(1, 30, (n,), generator=g)]


def _batch_by_batch(model, motions, batch):  # noqa: ANN001, ANN202
    parts = [
        beam_describe(model, *pad_motions(motions[i : i + batch]), DescriptionConfig(4, 4))
        for i in range(0, len(motions), batch)
    ]
    return merge_beam_results(parts)


@pytest.mark.parametrize(("batch", "workers"), [(8, 1), (8, 2), (5, 3), (100, 2)])
def test_describe_many_equals_batch_by_batch_decoding_in_the_given_order(batch: int, workers: int):
    model, motions = _model(), _motions()
    expected = _batch_by_batch(model, motions, 37)  # one batch: no padding difference from sorting
    got = describe_many(model, motions, batch, DescriptionConfig(4, 4), workers=workers)
    steps = max(expected.tokens.shape[-1], got.tokens.shape[-1])
    pad = lambda t: torch.nn.functional.pad(t, (0, steps - t.shape[-1]), value=PAD_ID)  # noqa: E731
    assert got.tokens.shape[:2] == (37, 4)
    assert torch.equal(pad(got.tokens), pad(expected.tokens))
    assert torch.equal(got.lengths, expected.lengths) and torch.equal(got.finished, expected.finished)
    torch.testing.assert_close(got.scores, expected.scores, atol=1e-5, rtol=1e-5)
    assert bool(got.finished.any()) and not bool(got.finished.all())  # the case has both kinds


def test_describe_many_restores_the_thread_count():
    before = torch.get_num_threads()
    describe_many(_model(), _motions(12), 4, DescriptionConfig(2, 5), workers=2)
    assert torch.get_num_threads() == before


def test_merge_pads_the_shorter_results_with_pad():
    model, motions = _model(), _motions(6)
    a = beam_describe(model, *pad_motions(motions[:3]), DescriptionConfig(2, 3))
    b = beam_describe(model, *pad_motions(motions[3:]), DescriptionConfig(2, 9))
    merged = merge_beam_results([a, b])
    assert merged.tokens.shape == (6, 2, max(a.tokens.shape[-1], b.tokens.shape[-1]))
    assert bool((merged.tokens[:3, :, a.tokens.shape[-1] :] == PAD_ID).all())
    assert torch.equal(merged.scores, torch.cat([a.scores, b.scores]))


@pytest.mark.parametrize(("kwargs", "message"), [({"batch_size": 0}, "batch_size"), ({"workers": 0}, "workers")])
def test_describe_many_rejects_bad_settings(kwargs: dict, message: str):
    with pytest.raises(ValueError, match=message):
        describe_many(_model(), _motions(3), **kwargs)


def test_describe_many_needs_a_motion():
    with pytest.raises(ValueError, match="at least one motion"):
        describe_many(_model(), [])
