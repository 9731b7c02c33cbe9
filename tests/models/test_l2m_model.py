import math

import pytest
import torch
from helpers import assert_steps_follow_teacher_forcing

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.gru import LayerNormBiGRU, LayerNormGRUCell, reverse_padded
from m2l_l2m.models.l2m import PAPER_PARAMETERS, L2MConfig, LanguageToMotion, parameter_report
from m2l_l2m.models.mdn import (
    MixtureDensityHead,
    component_log_densities,
    frame_log_likelihood,
    joint_log_likelihood,
    mdn_loss,
    sample_frames,
)


def test_embedding_and_head_match_the_paper_exactly():
    report = parameter_report(LanguageToMotion(L2MConfig(vocab_size=1344)))
    assert report["head"] == (3 * 400 + 1) * 1781
    assert report["embedding_and_head"] == PAPER_PARAMETERS["embedding_and_head"] == 2_224_997


def _plain_ln_gru_step(cell: LayerNormGRUCell, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
    """Gate by gate, with torch's own layer_norm: the reference the fused cell must match."""
    hid = cell.hidden_size
    out = []
    gates = {}
    for g in range(3):
        wi, wh = cell.weight_ih[g * hid : (g + 1) * hid], cell.weight_hh[g * hid : (g + 1) * hid]
        gi = torch.nn.functional.layer_norm(x @ wi.t(), (hid,), cell.ln_ih_weight[g], cell.ln_ih_bias[g])
        gh = torch.nn.functional.layer_norm(h @ wh.t(), (hid,), cell.ln_hh_weight[g], cell.ln_hh_bias[g])
        gates[g] = (gi, gh)
    r = torch.sigmoid(gates[0][0] + gates[0][1])
    z = torch.sigmoid(gates[1][0] + gates[1][1])
    n = torch.tanh(gates[2][0] + r * gates[2][1])
    out = (1 - z) * n + z * h
    return out


def test_fused_layer_norm_gru_matches_a_plain_gate_by_gate_step():
    torch.manual_seed(0)
    cell = LayerNormGRUCell(7, 5)
    with torch.no_grad():
        cell.ln_ih_weight.uniform_(0.5, 1.5)
        cell.ln_hh_bias.uniform_(-0.2, 0.2)
    x, h = torch.randn(3, 7), torch.randn(3, 5)
    fused = cell.step(cell.project_inputs(x), h)
    torch.testing.assert_close(fused, _plain_ln_gru_step(cell, x, h), atol=1e-5, rtol=1e-5)


def test_bidirectional_context_ignores_padding():
    torch.manual_seed(1)
    rnn = LayerNormBiGRU(4, 6, num_layers=2).eval()
    x = torch.randn(2, 5, 4)
    lengths = torch.tensor([5, 3])
    padded = x.clone()
    padded[1, 3:] = 50.0
    _, c1 = rnn(x, lengths)
    _, c2 = rnn(padded, lengths)
    torch.testing.assert_close(c1, c2)
    _, alone = rnn(x[1:, :3], torch.tensor([3]))
    torch.testing.assert_close(c1[1:], alone, atol=1e-6, rtol=1e-5)


def test_reverse_padded_keeps_padding_in_place():
    x = torch.arange(6.0).reshape(1, 6, 1).repeat(2, 1, 1)
    out = reverse_padded(x, torch.tensor([6, 4]))
    assert out[0, :, 0].tolist() == [5, 4, 3, 2, 1, 0]
    assert out[1, :, 0].tolist() == [3, 2, 1, 0, 4, 5]


def test_exact_likelihood_matches_a_direct_computation():
    torch.manual_seed(2)
    head = MixtureDensityHead(8, joints=3, components=4)
    params = head(torch.randn(5, 8))
    x = torch.randn(5, 3)
    weights = params.log_weights.exp()
    normal = torch.distributions.Normal(params.means, params.scales)
    direct = torch.log((weights * normal.log_prob(x[:, None]).sum(-1).exp()).sum(-1))
    torch.testing.assert_close(joint_log_likelihood(params, x), direct, atol=1e-5, rtol=1e-5)
    frames = torch.cat([x, torch.ones(5, 1)], -1)
    expected = direct + torch.nn.functional.logsigmoid(params.active_logit)
    torch.testing.assert_close(frame_log_likelihood(params, frames), expected, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("kind", ["surrogate", "exact"])
def test_losses_are_finite_for_extreme_inputs(kind: str):
    torch.manual_seed(3)
    head = MixtureDensityHead(8, joints=44, components=20, min_scale=1e-3)
    x = torch.randn(2, 6, 8, requires_grad=True)
    with torch.no_grad():
        head.linear.bias[20 + 880 : 20 + 1760] = -50.0  # scales at their floor
    params = head(x * 100)
    targets = torch.cat([torch.full((2, 6, 44), 1e4), torch.ones(2, 6, 1)], -1)  # far off
    mask = torch.ones(2, 6, dtype=torch.bool)
    joint, flag = mdn_loss(params, targets, mask, mask, kind)
    (joint + flag).backward()
    assert torch.isfinite(joint) and torch.isfinite(flag)
    assert torch.isfinite(x.grad).all()


def test_loss_masks_and_rejects_unknown_kinds():
    head = MixtureDensityHead(4, joints=2, components=2)
    params = head(torch.randn(1, 3, 4))
    targets = torch.randn(1, 3, 3)
    some = torch.tensor([[True, True, False]])
    changed = targets.clone()
    changed[0, 2] = 1e6
    assert mdn_loss(params, targets, some, some)[0] == mdn_loss(params, changed, some, some)[0]
    with pytest.raises(ValueError, match="surrogate' or 'exact"):
        mdn_loss(params, targets, some, some, "other")


def test_surrogate_is_an_upper_bound_of_the_exact_loss():
    torch.manual_seed(4)
    params = MixtureDensityHead(8, joints=5, components=6)(torch.randn(4, 8))
    x = torch.randn(4, 5)
    surrogate = -(params.log_weights.exp() * component_log_densities(params, x)).sum(-1)
    exact = -joint_log_likelihood(params, x)
    assert (surrogate >= exact - 1e-5).all()  # Jensen


def test_sampling_follows_the_given_noise():
    head = MixtureDensityHead(4, joints=2, components=3)
    params = head(torch.randn(2, 4))
    noise = torch.zeros(2, 5, 4)
    noise[..., 0] = 1e-6  # the first component
    noise[..., 1] = 0.0  # flag on whenever p > 0
    frames = sample_frames(params, noise)
    torch.testing.assert_close(frames[:, 0, :2], params.means[:, 0])
    assert frames[..., -1].eq(1).all()


def test_teacher_forcing_equals_stepwise_decoding():
    torch.manual_seed(5)
    model = LanguageToMotion(L2MConfig(vocab_size=15, decoder_units=16, encoder_units=8, components=3)).eval()
    assert model.decoder.head.linear.in_features == model.cfg.decoder_layers * model.cfg.decoder_units
    words, lengths = torch.randint(4, 15, (2, 4)), torch.tensor([4, 2])
    motion = torch.randn(2, 5, 45)
    full = model(words, lengths, motion)
    assert_steps_follow_teacher_forcing(model, words, lengths, motion, full, steps=3, rtol=1e-4)


def test_beta_nll_weights_each_dimension_by_its_scale_without_gradient_through_the_weight():
    from m2l_l2m.models.mdn import MixtureParams, mdn_loss

    # one component, one joint, one step: -log N(x | mu, sigma) times sigma^(2 beta)
    mu = torch.tensor([[[[0.5]]]], requires_grad=True)
    sigma = torch.tensor([[[[2.0]]]], requires_grad=True)
    params = MixtureParams(torch.zeros(1, 1, 1), mu, sigma, torch.zeros(1, 1))
    targets, mask = torch.tensor([[[1.5, 1.0]]]), torch.ones(1, 1, dtype=torch.bool)
    plain, _ = mdn_loss(params, targets, mask, mask)
    nll = 0.5 * (0.5**2 + math.log(2 * math.pi)) + math.log(2.0)  # z = (1.5 - 0.5) / 2
    assert float(plain) == pytest.approx(nll)
    weighted, _ = mdn_loss(params, targets, mask, mask, beta=0.5)
    assert float(weighted) == pytest.approx(nll * 2.0)  # sigma^(2 * 0.5)
    (grad_mu,) = torch.autograd.grad(weighted, mu)
    assert float(grad_mu) == pytest.approx((0.5 - 1.5) / 2.0**2 * 2.0)  # the mean's gradient times sigma
    with pytest.raises(ValueError, match="needs model.loss=surrogate"):
        mdn_loss(params, targets, mask, mask, kind="exact", beta=0.5)


def _reads(encoder: torch.nn.Module, words: torch.Tensor) -> torch.Tensor:
    """The ids the encoder's embedding is handed for ``words`` (its lookup recorded)."""
    seen = []
    handle = encoder.embedding.register_forward_hook(lambda _m, args, _out: seen.append(args[0].clone()))
    encoder(words, torch.tensor([words.shape[1]] * words.shape[0]))
    handle.remove()
    return seen[0]


def test_word_dropout_reads_words_as_unk_in_training_only_and_never_the_special_tokens():
    from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, UNK_ID
    from m2l_l2m.models.l2m import SentenceEncoder

    torch.manual_seed(0)
    words = torch.tensor([[SOS_ID, 5, 6, 7, EOS_ID, PAD_ID]] * 200)
    encoder = SentenceEncoder(L2MConfig(vocab_size=10, word_dropout=0.5))
    read = _reads(encoder.train(), words)
    assert torch.equal(read[:, [0, 4, 5]], words[:, [0, 4, 5]])  # SOS, EOS and PAD are never dropped
    dropped = (read[:, 1:4] == UNK_ID).float().mean().item()
    assert 0.4 < dropped < 0.6 and ((read[:, 1:4] == UNK_ID) | (read[:, 1:4] == words[:, 1:4])).all()
    assert torch.equal(_reads(encoder.eval(), words), words)  # generation reads every word


def test_no_word_dropout_draws_nothing_from_the_random_stream():
    from m2l_l2m.models.l2m import SentenceEncoder

    encoder = SentenceEncoder(L2MConfig(vocab_size=10, dropout=0.0)).train()
    torch.manual_seed(3)
    _reads(encoder, torch.tensor([[1, 5, 6, 2]]))
    assert torch.equal(torch.rand(1), (torch.manual_seed(3), torch.rand(1))[1])


def test_word_dropout_must_be_a_share_below_one():
    with pytest.raises(ConfigError, match="word_dropout"):
        L2MConfig(vocab_size=10, word_dropout=1.0)
