"""Classifier-free guidance of the token decoder: the null context in training, the guided step
against two plain passes, scale 0 equal to the plain searches, and the refusals."""

import pytest
import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.guidance import guided, stack_states
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.decoding.token_generate import search_tokens
from m2l_l2m.decoding.token_sampling import sample_search
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.l2m_tokens import TokenL2MConfig, TokenLanguageToMotion
from m2l_l2m.models.m2l import reorder_state


def _model(dropout: float = 0.25, progress_input: bool = False) -> TokenLanguageToMotion:
    torch.manual_seed(3)
    cfg = TokenL2MConfig(vocab_size=9, codes=6, encoder_units=8, embedding_size=8, decoder_units=16,
                         token_embedding_size=8, progress_input=progress_input, guidance_dropout=dropout)  # fmt: skip
    model = TokenLanguageToMotion(cfg)
    with torch.no_grad():
        model.null_context.normal_()  # a null context unlike any sentence's, as training makes it
        model.decoder.output.bias[EOS_ID] += 1.0
    return model.eval()


def _sentences(b: int = 3) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(5)
    lengths = torch.randint(3, 7, (b,), generator=g)
    return torch.randint(4, 9, (b, int(lengths.max())), generator=g), lengths


def test_training_reads_the_null_context_for_a_share_of_the_sentences_only():
    model = _model(dropout=0.5).train()
    context = torch.randn(400, 16)
    torch.manual_seed(0)
    dropped = model.dropped_context(context)
    is_null = (dropped == model.null_context).all(dim=1)
    assert 0.4 < is_null.float().mean() < 0.6
    assert torch.equal(dropped[~is_null], context[~is_null])
    assert torch.equal(model.eval().dropped_context(context), context)  # eval: every sentence its own
    plain = TokenLanguageToMotion(TokenL2MConfig(vocab_size=9, codes=6, encoder_units=8)).train()
    assert plain.null_context is None and "null_context" not in plain.state_dict()  # old checkpoints load
    before = torch.random.get_rng_state()
    assert plain.dropped_context(context) is context
    assert torch.equal(torch.random.get_rng_state(), before)  # no draw: the default trains as before


def test_the_guided_step_mixes_the_conditional_and_the_null_passes():
    model = _model()
    words, lengths = _sentences()
    scale = 1.5
    conditional, _ = model.initial_state(words, lengths)
    unconditional = model.unconditional_state(3)
    step, reorder = guided(model.step, reorder_state, scale)
    state = stack_states(conditional, unconditional)
    tokens = torch.full((3,), SOS_ID)
    for _ in range(3):  # a few steps, with a reorder between them (rows 2, 0, 0)
        log_p, state = step(tokens, state)
        lp_c, conditional = model.step(tokens, conditional)
        lp_u, unconditional = model.step(tokens, unconditional)
        torch.testing.assert_close(log_p, torch.log_softmax((1 + scale) * lp_c - scale * lp_u, -1))
        index = torch.tensor([2, 0, 0])
        state = reorder(state, index)
        conditional, unconditional = reorder_state(conditional, index), reorder_state(unconditional, index)
        tokens = log_p[index].argmax(dim=-1)
    assert state.hidden.shape[1] == 6


@pytest.mark.parametrize("strategy", ["beam", "sample"])
def test_guidance_zero_searches_as_the_plain_decoder(strategy: str):
    model = _model()
    words, lengths = _sentences()
    state, _ = model.initial_state(words, lengths)
    stacked = stack_states(state, model.unconditional_state(3))
    step, reorder = guided(model.step, reorder_state, 0.0)
    args = (SOS_ID, EOS_ID, PAD_ID)
    if strategy == "beam":
        plain = lean_beam_search(model.step, reorder_state, state, 3, 3, 7, *args)
        mixed = lean_beam_search(step, reorder, stacked, 3, 3, 7, *args)
    else:
        plain = sample_search(model.step, reorder_state, state, 3, 3, 7, *args, seed=4)
        mixed = sample_search(step, reorder, stacked, 3, 3, 7, *args, seed=4)
    assert torch.equal(plain.tokens, mixed.tokens)
    torch.testing.assert_close(plain.scores, mixed.scores, atol=1e-5, rtol=1e-5)


def test_the_search_guides_with_the_progress_input_and_is_seeded():
    model = _model(progress_input=True)
    words, lengths = _sentences()
    cfg = TokenGenerationConfig(width=3, max_length=9, seed=2, guidance=2.0)
    a, _ = search_tokens(model, words, lengths, cfg)
    b, _ = search_tokens(model, words, lengths, cfg)
    plain, _ = search_tokens(model, words, lengths, cfg.replace(guidance=0.0))
    assert torch.equal(a.tokens, b.tokens) and a.tokens.shape[:2] == (3, 3)
    assert not torch.equal(a.tokens, plain.tokens)  # the null context's pass changes what is drawn


def test_guidance_refusals_name_the_setting():
    with pytest.raises(ConfigError, match="guidance_dropout must be in"):
        TokenL2MConfig(vocab_size=9, codes=6, guidance_dropout=1.0)
    with pytest.raises(ConfigError, match="not with model.net.attention"):
        TokenL2MConfig(vocab_size=9, codes=6, guidance_dropout=0.1, attention=True)
    with pytest.raises(ConfigError, match="model.generation.guidance"):
        TokenGenerationConfig(guidance=-1.0)
    plain = TokenLanguageToMotion(TokenL2MConfig(vocab_size=9, codes=6, encoder_units=8)).eval()
    words, lengths = _sentences()
    with pytest.raises(ConfigError, match="trained with model.net.guidance_dropout"):
        search_tokens(plain, words, lengths, TokenGenerationConfig(guidance=1.0, end="eos"))
