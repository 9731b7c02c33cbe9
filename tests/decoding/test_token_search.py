"""The token model's searches: the shared beam search, seeded top-k / nucleus sampling, the token
layout, and the validated generation settings."""

import math

import pytest
import torch
from oracles import beam_search_reference

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.search import BeamResult
from m2l_l2m.decoding.token_generate import search_tokens
from m2l_l2m.decoding.token_sampling import sample_search, truncated_distribution
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.decoding_state import reorder_state
from m2l_l2m.models.l2m_tokens import (
    CODE_OFFSET,
    TokenL2MConfig,
    TokenLanguageToMotion,
    code_sequences,
    tokens_to_codes,
)


def _model(seed: int = 0, attention: bool = False, progress_input: bool = False) -> TokenLanguageToMotion:
    torch.manual_seed(seed)
    cfg = TokenL2MConfig(vocab_size=9, codes=6, encoder_units=8, embedding_size=8, decoder_units=16,
                         token_embedding_size=8, attention=attention, posture_features=3,
                         progress_input=progress_input)  # fmt: skip
    model = TokenLanguageToMotion(cfg)
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += 1.0  # so that sequences end inside max_length
    return model.eval()


def _sentences(b: int = 3):
    g = torch.Generator().manual_seed(5)
    lengths = torch.randint(3, 7, (b,), generator=g)
    return torch.randint(4, 9, (b, int(lengths.max())), generator=g), lengths


@pytest.mark.parametrize(("attention", "progress"), [(False, False), (True, False), (False, True)])
def test_the_shared_beam_search_equals_the_per_example_search(attention: bool, progress: bool):
    model = _model(1, attention, progress_input=progress)
    words, lengths = _sentences()
    cfg = TokenGenerationConfig(strategy="beam", width=3, max_length=7, min_length=0, end="eos")
    batched, _ = search_tokens(model, words, lengths, cfg)
    state, context = model.initial_state(words, lengths)
    if progress:
        state = model.decoder.with_totals(state, model.predict(context)[1].exp())
    single = beam_search_reference(model.step, reorder_state, state, 3, 3, 7, SOS_ID, EOS_ID, PAD_ID)
    assert torch.equal(batched.tokens, single.tokens)
    torch.testing.assert_close(batched.scores, single.scores, atol=1e-5, rtol=1e-5)


def test_min_length_keeps_eos_away():
    model = _model(2)
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += 20.0  # EOS would win at once
    words, lengths = _sentences()
    for strategy in ("beam", "sample"):
        cfg = TokenGenerationConfig(strategy=strategy, width=2, max_length=8, min_length=3, end="eos")
        result, _ = search_tokens(model, words, lengths, cfg)
        assert (result.lengths == 4).all()  # three codes, then EOS
        assert (result.tokens[:, :, :3] >= CODE_OFFSET).all()


def _teacher_forced_log_prob(model, words, lengths, tokens, n):  # noqa: ANN001, ANN202
    inputs = torch.cat([torch.full((1, 1), SOS_ID), tokens[None, : n - 1]], dim=1)
    logits = model(words, lengths, inputs).logits
    return torch.log_softmax(logits, -1)[0].gather(1, tokens[None, :n].t()).sum()


def test_sampling_is_seeded_ranked_and_scored_by_the_model():
    model = _model(3)
    words, lengths = _sentences(2)
    cfg = TokenGenerationConfig(strategy="sample", width=4, max_length=9, top_p=0.95, seed=7, end="eos")
    a, _ = search_tokens(model, words, lengths, cfg)
    b, _ = search_tokens(model, words, lengths, cfg)
    other, _ = search_tokens(model, words, lengths, cfg.replace(seed=8))
    assert torch.equal(a.tokens, b.tokens) and torch.equal(a.scores, b.scores)
    assert not torch.equal(a.tokens, other.tokens)
    assert (a.scores[:, :-1] >= a.scores[:, 1:]).all()
    for i in range(2):
        for k in range(4):
            n = int(a.lengths[i, k])
            expected = _teacher_forced_log_prob(model, words[i : i + 1], lengths[i : i + 1], a.tokens[i, k], n)
            torch.testing.assert_close(a.scores[i, k], expected, atol=1e-4, rtol=1e-4)


def test_top_k_one_is_greedy():
    model = _model(4)
    words, lengths = _sentences(2)
    top1 = TokenGenerationConfig(strategy="sample", width=3, max_length=6, top_k=1, top_p=1.0, min_length=0, end="eos")
    sampled, _ = search_tokens(model, words, lengths, top1)
    greedy, _ = search_tokens(model, words, lengths, top1.replace(strategy="beam", width=1))
    for k in range(3):
        steps = min(sampled.tokens.shape[2], greedy.tokens.shape[2])
        assert torch.equal(sampled.tokens[:, k, :steps], greedy.tokens[:, 0, :steps])


@pytest.mark.parametrize("strategy", ["beam", "sample"])
def test_the_predicted_duration_bounds_every_motion(strategy: str):
    model = _model(6)
    words, lengths = _sentences()
    with torch.no_grad():
        model.duration[-1].bias.fill_(torch.tensor(6.0).log().item())  # about 6 codes, whatever the sentence
        model.duration[-1].weight.zero_()
    for bias, expected in ((20.0, 5), (-20.0, 7)):  # EOS very likely: refused until 5; never: forced at 7
        with torch.no_grad():
            model.decoder.output.bias[EOS_ID] = bias
        cfg = TokenGenerationConfig(strategy=strategy, width=2, max_length=20, duration_slack=0.15)
        result, _ = search_tokens(model, words, lengths, cfg)
        assert (result.lengths == expected + 1).all() and result.finished.all()  # codes, then EOS
    with pytest.raises(ValueError, match="duration head"):
        model.duration = None
        search_tokens(model, words, lengths, TokenGenerationConfig())


@pytest.mark.parametrize("strategy", ["beam", "sample"])
def test_given_code_counts_fix_every_motions_length(strategy: str):
    model = _model(7)
    words, lengths = _sentences()
    codes = torch.tensor([3, 5, 1])
    for bias in (20.0, -20.0):  # EOS very likely, or never: the counts hold either way
        with torch.no_grad():
            model.decoder.output.bias[EOS_ID] = bias
        cfg = TokenGenerationConfig(strategy=strategy, width=2, max_length=20)
        result, _ = search_tokens(model, words, lengths, cfg, codes=codes)
        assert (result.lengths == (codes + 1)[:, None]).all() and result.finished.all()


@pytest.mark.parametrize("attention", [False, True])
def test_with_the_progress_input_steps_equal_teacher_forcing(attention: bool):
    model = _model(9, attention, progress_input=True)
    words, lengths = _sentences()
    counts = torch.tensor([4, 2, 6])
    tokens_in = torch.cat([torch.full((3, 1), SOS_ID), torch.randint(CODE_OFFSET, 9, (3, 5))], dim=1)
    full = torch.log_softmax(model(words, lengths, tokens_in, counts).logits, -1)
    state, _ = model.initial_state(words, lengths)
    state = model.decoder.with_totals(state, counts.float())
    for t in range(tokens_in.shape[1]):
        lp, state = model.step(tokens_in[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)
    assert torch.equal(state.elapsed, torch.full((3,), 6.0))
    other = torch.log_softmax(model(words, lengths, tokens_in, counts + 3).logits, -1)
    assert not torch.allclose(other, full, atol=1e-4)  # the decoder reads the length it goes towards
    with pytest.raises(ValueError, match="totals"):
        model(words, lengths, tokens_in)
    with pytest.raises(ValueError, match="with_totals"):
        model.step(tokens_in[:, 0], model.initial_state(words, lengths)[0])


def test_the_search_paces_the_progress_input_by_the_forced_or_the_predicted_length():
    model = _model(10, progress_input=True)
    words, lengths = _sentences()
    seen = []
    step = model.step

    def recording_step(tokens, state):
        seen.append(state.total.clone())
        return step(tokens, state)

    model.step = recording_step
    codes = torch.tensor([3, 5, 1])
    cfg = TokenGenerationConfig(strategy="beam", width=2, max_length=20)
    search_tokens(model, words, lengths, cfg, codes=codes)
    assert torch.equal(seen[0], codes.float())  # the first step runs once per sentence
    seen.clear()
    search_tokens(model, words, lengths, cfg)
    _, context = model.initial_state(words, lengths)
    torch.testing.assert_close(seen[0], model.predict(context)[1].exp())
    with pytest.raises(ConfigError, match="duration_head"):
        TokenL2MConfig(vocab_size=9, codes=6, progress_input=True, duration_head=False)


def test_truncated_distribution_exact_cases():
    log_probs = torch.tensor([[0.5, 0.3, 0.15, 0.05]]).log()
    torch.testing.assert_close(truncated_distribution(log_probs, 1.0, 2, 1.0), torch.tensor([[0.625, 0.375, 0, 0]]))
    torch.testing.assert_close(truncated_distribution(log_probs, 1.0, 0, 0.7), torch.tensor([[0.625, 0.375, 0, 0]]))
    torch.testing.assert_close(truncated_distribution(log_probs, 1.0, 0, 0.2), torch.tensor([[1.0, 0, 0, 0]]))
    torch.testing.assert_close(truncated_distribution(log_probs, 1.0, 0, 1.0), torch.tensor([[0.5, 0.3, 0.15, 0.05]]))
    hot = truncated_distribution(log_probs, 0.5, 0, 1.0)  # p^2 renormalised
    torch.testing.assert_close(hot, torch.tensor([[0.25, 0.09, 0.0225, 0.0025]]) / 0.365)


def test_sample_search_refuses_bad_settings():
    model = _model(5)
    words, lengths = _sentences(1)
    state, _ = model.initial_state(words, lengths)
    with pytest.raises(ValueError, match="top_p"):
        sample_search(model.step, reorder_state, state, 1, 2, 5, SOS_ID, EOS_ID, PAD_ID, top_p=0.0)


def _sticky_step(tokens: torch.Tensor, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """A decoder over 4 codes after the special tokens that repeats its last code with p 0.91 (0.03
    for each other code and for EOS); after the start token the codes are equally likely."""
    vocab = CODE_OFFSET + 4
    probs = torch.full((tokens.shape[0], vocab), 0.03)
    probs[:, [PAD_ID, SOS_ID]] = 0.0
    repeat = tokens >= CODE_OFFSET
    probs[repeat, tokens[repeat]] = 0.91
    probs[~repeat, CODE_OFFSET:] = 0.97 / 4
    return probs.log(), state


def test_the_repeat_penalty_lowers_the_last_codes_chance_of_coming_again():
    state = torch.zeros(2, 1)

    def repeats(penalty: float) -> tuple[float, BeamResult]:
        result = sample_search(_sticky_step, lambda s, i: s[i], state, 2, 5, 12, SOS_ID, EOS_ID, PAD_ID,
                               min_length=12, repeat_penalty=penalty)  # fmt: skip
        codes = result.tokens[..., :-1]  # EOS is forced at the last step
        return float((codes[..., 1:] == codes[..., :-1]).float().mean()), result

    assert repeats(0.0)[0] > 0.8
    assert repeats(50.0)[0] == 0.0  # the last code's share falls to 0.91 e^-50
    # exp(-3.41) x 0.91 = 0.03 against 0.03 x 3 other codes (EOS is refused before min_length): 1 in 4
    assert 0.05 < repeats(3.41)[0] < 0.45
    # the scores stay the model's own log probabilities: 0.97 / 4 first, then 0.03 per other code, EOS
    _, never = repeats(50.0)
    expected = torch.tensor(0.97 / 4).log() + 10 * torch.tensor(0.03).log() + torch.tensor(0.03).log()
    torch.testing.assert_close(never.scores, expected.expand(2, 5))
    with pytest.raises(ValueError, match="repeat_penalty"):
        sample_search(_sticky_step, lambda s, i: s[i], state, 2, 5, 12, SOS_ID, EOS_ID, PAD_ID, repeat_penalty=-1.0)
    with pytest.raises(ValueError, match="model.generation.repeat_penalty"):
        TokenGenerationConfig(repeat_penalty=-0.5)


def test_token_layout_round_trips():
    codes, counts = torch.tensor([[4, 0, 2], [1, 0, 0]]), torch.tensor([3, 1])
    tokens, lengths = code_sequences(codes, counts)
    assert tokens.tolist() == [[SOS_ID, 7, 3, 5, EOS_ID], [SOS_ID, 4, EOS_ID, PAD_ID, PAD_ID]]
    assert lengths.tolist() == [5, 3]
    searched = tokens[:, 1:]  # as a search writes them: codes, then EOS
    back, n = tokens_to_codes(searched, lengths - 1, torch.tensor([True, True]))
    assert n.tolist() == [3, 1] and back[0].tolist() == [4, 0, 2, 0] and back[1, :1].tolist() == [1]
    unfinished, n = tokens_to_codes(torch.tensor([[5, 6]]), torch.tensor([2]), torch.tensor([False]))
    assert n.tolist() == [2] and unfinished.tolist() == [[2, 3]]


def test_generation_settings_are_checked_when_built():
    assert TokenGenerationConfig.from_dict({"width": 3, "top_k": None}).width == 3
    with pytest.raises(ValueError, match="topk"):
        TokenGenerationConfig.from_dict({"topk": 3})
    with pytest.raises(ValueError, match="model.generation.strategy"):
        TokenGenerationConfig(strategy="greedy")
    with pytest.raises(ValueError, match="model.generation.top_p"):
        TokenGenerationConfig(top_p=1.5)
    with pytest.raises(ValueError, match="min_length"):
        TokenGenerationConfig(min_length=5, max_length=5)
    with pytest.raises(ValueError, match="model.generation.end"):
        TokenGenerationConfig(end="flag")
    with pytest.raises(ValueError, match="model.generation.width"):
        TokenGenerationConfig().replace(width=0)


def _count_model(seed: int = 11, span_input: bool = False, pace_input: bool = False, hide_counts: bool = False,
                 count_heads: bool = False, count_word_dropout: float = 0.0):  # fmt: skip
    from m2l_l2m.data.text import Vocabulary, count_lexicon

    vocab = Vocabulary(["PAD", "SOS", "EOS", "UNK", "a", "twice", "three", "times", "waves", "3"])
    torch.manual_seed(seed)
    cfg = TokenL2MConfig(vocab_size=len(vocab), codes=6, encoder_units=8, embedding_size=8, decoder_units=16,
                         token_embedding_size=8, posture_features=3, progress_input=True,
                         count_input=True, span_input=span_input, pace_input=pace_input,
                         hide_counts=hide_counts, count_heads=count_heads,
                         count_word_dropout=count_word_dropout)  # fmt: skip
    return TokenLanguageToMotion(cfg, count_lexicon(vocab)).eval(), vocab


def test_the_model_reads_the_named_count_from_word_ids_as_the_text_parser_does():
    from m2l_l2m.data.text import named_count, tokenize

    model, vocab = _count_model()
    sentences = ["a waves three times", "a waves twice", "a waves", "three a waves", "twice three times"]
    ids = [vocab.encode(tokenize(s)) for s in sentences]
    words = torch.zeros(len(ids), max(map(len, ids)), dtype=torch.long)
    for i, row in enumerate(ids):
        words[i, : len(row)] = torch.tensor(row)
    expected = [named_count(tokenize(s)) or 0 for s in sentences]
    assert expected == [3, 2, 0, 0, 2]
    assert model.named_counts(words).tolist() == expected
    with pytest.raises(ConfigError, match="count_lexicon"):
        TokenLanguageToMotion(model.cfg)
    with pytest.raises(ConfigError, match="progress_input"):
        TokenL2MConfig(vocab_size=9, codes=6, count_input=True)


def test_hidden_counts_read_as_unk_by_the_encoder_and_as_counts_by_the_count_input():
    from m2l_l2m.data.text import UNK_ID

    model, vocab = _count_model(hide_counts=True)
    sentences = [["a", "waves", "three", "times"], ["a", "waves", "3", "times"], ["a", "waves", "twice"],
                 ["three", "a", "waves"]]  # fmt: skip
    rows = [vocab.encode(s) for s in sentences]  # SOS ... EOS
    words = torch.tensor([row + [PAD_ID] * (6 - len(row)) for row in rows])
    read = model.encoder_words(words)
    ids = vocab.index
    assert read[:, 1:5].tolist() == [[ids["a"], ids["waves"], UNK_ID, ids["times"]]] * 2 + [
        [ids["a"], ids["waves"], UNK_ID, EOS_ID], [ids["three"], ids["a"], ids["waves"], EOS_ID]]  # fmt: skip
    assert model.named_counts(words).tolist() == [3, 3, 2, 0]
    lengths = torch.tensor([6, 6, 5, 5])
    contexts = model.initial_state(words, lengths)[1]
    torch.testing.assert_close(contexts[0], contexts[1])  # "three times" and "3 times" read alike
    assert _count_model()[0].encoder_words(words).equal(words)
    with pytest.raises(ConfigError, match="hide_counts needs"):
        TokenL2MConfig(vocab_size=9, codes=6, hide_counts=True)


def test_count_word_dropout_hides_the_count_words_of_a_share_of_training_sentences_only():
    from m2l_l2m.data.text import UNK_ID

    model, vocab = _count_model(count_word_dropout=0.5)
    words = torch.tensor([vocab.encode(["a", "waves", "three", "times"])] * 400)
    assert model.encoder_words(words).equal(words)  # generation reads every word
    model.train()
    torch.manual_seed(0)
    read = model.encoder_words(words)
    hidden = read[:, 3] == UNK_ID
    assert 0.4 < hidden.float().mean() < 0.6
    assert read[:, [1, 2, 4]].equal(words[:, [1, 2, 4]])  # only the count's number
    with pytest.raises(ConfigError, match="count_word_dropout must be in"):
        TokenL2MConfig(vocab_size=9, codes=6, count_word_dropout=1.0)
    with pytest.raises(ConfigError, match="count_word_dropout needs"):
        TokenL2MConfig(vocab_size=9, codes=6, count_word_dropout=0.2)


def test_count_heads_read_the_named_count_beside_the_context_so_hidden_counts_still_set_the_length():
    model, vocab = _count_model(hide_counts=True, count_heads=True, span_input=True)
    words = torch.tensor([vocab.encode(["a", "waves", "three", "times"]), vocab.encode(["a", "waves", "3", "times"]),
                          vocab.encode(["a", "waves", "twice"]) + [PAD_ID]])  # fmt: skip
    lengths = torch.tensor([6, 6, 5])
    _, heads = model.initial_state(words, lengths)
    assert heads.shape == (3, 2 * 8 + 2)
    torch.testing.assert_close(
        heads[:, -2:], torch.tensor([[math.log(4), 1.0], [math.log(4), 1.0], [math.log(3), 1.0]])
    )
    _, log_count, rests, _ = model.predict(heads)
    torch.testing.assert_close(log_count[0], log_count[1])  # "three times" and "3 times": the same count
    assert abs(float(log_count[0] - log_count[2])) > 1e-4  # the count, not the hidden word, moves it
    tokens_in = torch.full((3, 1), SOS_ID)
    out = model(words, lengths, tokens_in, torch.tensor([4, 4, 4]), torch.tensor([[0, 4]] * 3))
    torch.testing.assert_close(out.log_count, log_count)
    torch.testing.assert_close(out.rests, rests)
    with pytest.raises(ConfigError, match="count_heads needs"):
        TokenL2MConfig(vocab_size=9, codes=6, count_heads=True)


def test_with_the_count_input_steps_equal_teacher_forcing_and_the_count_matters():
    model, vocab = _count_model()
    words = torch.tensor(
        [vocab.encode(["a", "waves", "three", "times"]), vocab.encode(["a", "waves", "twice"]) + [PAD_ID]]
    )
    lengths = torch.tensor([6, 5])
    counts = torch.tensor([5, 4])
    tokens_in = torch.cat([torch.full((2, 1), SOS_ID), torch.randint(CODE_OFFSET, 9, (2, 5))], dim=1)
    full = torch.log_softmax(model(words, lengths, tokens_in, counts).logits, -1)
    state, _ = model.initial_state(words, lengths)
    state = model.decoder.with_totals(state, counts.float(), model.named_counts(words))
    for t in range(tokens_in.shape[1]):
        lp, state = model.step(tokens_in[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)
    silent = model.decoder.with_totals(model.initial_state(words, lengths)[0], counts.float(), torch.zeros(2))
    lp1 = model.step(tokens_in[:, 1], model.step(tokens_in[:, 0], silent)[1])[0]
    assert not torch.allclose(lp1, full[:, 1], atol=1e-4)  # without the count, step 2 reads other inputs
    result, _ = search_tokens(model, words, lengths, TokenGenerationConfig(width=2, max_length=12))
    assert result.tokens.shape[:2] == (2, 2)


def test_count_phase_features_exact_values():
    from m2l_l2m.models.phases import count_phase_features

    out = count_phase_features(
        torch.tensor([0.0, 1.0, 2.0]), torch.tensor([4.0, 4.0, 4.0]), torch.tensor([2.0, 2.0, 0.0])
    )
    torch.testing.assert_close(out, torch.tensor([[0.0, 1.0, 1.0], [0.0, -1.0, 1.0], [0.0, 1.0, 0.0]]), atol=1e-6,
                               rtol=0)  # fmt: skip


def test_count_phase_features_over_the_action_span():
    from m2l_l2m.models.phases import count_phase_features

    elapsed = torch.tensor([0.0, 2.0, 3.0, 4.0, 7.0])
    span = torch.tensor([2.0, 6.0]).expand(5, 2)  # the action: steps 2 to 6 of 8
    out = count_phase_features(elapsed, torch.full((5,), 8.0), torch.full((5,), 2.0), span)
    expected = torch.tensor([[0.0, 1.0, 1.0], [0.0, 1.0, 1.0], [0.0, -1.0, 1.0], [0.0, 1.0, 1.0], [0.0, 1.0, 1.0]])
    torch.testing.assert_close(out, expected, atol=1e-6, rtol=0)  # still before 2 and after 6, two cycles in 4


def test_action_span_finds_the_moving_frames_between_rests():
    from m2l_l2m.models.phases import action_span

    frames = torch.zeros(3, 24, 2)
    frames[0, 6:14, 0] = torch.tensor([1.0, -1.0] * 4)  # moves from frame 6 to 14, padded after 20
    frames[2, :, 1] = torch.linspace(0, 1, 24)  # moves all the time
    lengths = torch.tensor([20, 12, 24])
    spans = action_span(frames, lengths)
    assert spans[1].tolist() == [0.0, 12.0]  # still: all action
    assert spans[2].tolist() == [0.0, 24.0]
    assert 4.0 <= spans[0, 0] <= 6.0 and 14.0 <= spans[0, 1] <= 16.0  # the 3-frame average widens it by one
    assert action_span(frames, lengths, stride=4)[0].tolist() == [(spans[0, 0] // 4).item(), 4.0]
    assert action_span(frames, lengths, stride=4)[1].tolist() == [0.0, 3.0]


def test_the_frame_span_in_steps_equals_the_action_span_at_every_stride():
    from m2l_l2m.models.phases import action_span, span_in_steps

    g = torch.Generator().manual_seed(3)
    frames = torch.randn(64, 30, 3, generator=g).cumsum(1) * (torch.rand(64, 30, 1, generator=g) > 0.5)
    frames[:4] = 0.0  # still motions: all action
    lengths = torch.randint(0, 31, (64,), generator=g)
    lengths[:2] = torch.tensor([0, 1])
    frame_span = action_span(frames, lengths)
    for stride in (1, 2, 3, 4):
        assert torch.equal(span_in_steps(frame_span, lengths, stride), action_span(frames, lengths, stride)), stride
    one = torch.zeros(2, 1, 3)  # fewer than 2 frames
    assert torch.equal(span_in_steps(action_span(one, torch.tensor([1, 0])), torch.tensor([1, 0]), 4),
                       action_span(one, torch.tensor([1, 0]), 4))  # fmt: skip


def test_with_the_span_input_steps_equal_teacher_forcing_and_the_search_uses_the_rest_head():
    from m2l_l2m.models.phases import rest_shares, spans_from_rests

    model, vocab = _count_model(12, span_input=True)
    words = torch.tensor(
        [vocab.encode(["a", "waves", "three", "times"]), vocab.encode(["a", "waves", "twice"]) + [PAD_ID]]
    )
    lengths, counts = torch.tensor([6, 5]), torch.tensor([5, 4])
    spans = torch.tensor([[1.0, 4.0], [0.0, 3.0]])
    tokens_in = torch.cat([torch.full((2, 1), SOS_ID), torch.randint(CODE_OFFSET, 9, (2, 5))], dim=1)
    out = model(words, lengths, tokens_in, counts, spans)
    full = torch.log_softmax(out.logits, -1)
    assert out.rests.shape == (2, 2) and bool(((out.rests > 0) & (out.rests < 1)).all())
    state, _ = model.initial_state(words, lengths)
    state = model.decoder.with_totals(state, counts.float(), model.named_counts(words), spans)
    state = reorder_state(state, torch.tensor([1, 0]))
    state = reorder_state(state, torch.tensor([1, 0]))  # the span goes with its row
    for t in range(tokens_in.shape[1]):
        lp, state = model.step(tokens_in[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)
    other = torch.log_softmax(model(words, lengths, tokens_in, counts, spans + 1).logits, -1)
    assert not torch.allclose(other, full, atol=1e-4)  # the decoder reads where the action lies
    torch.testing.assert_close(rest_shares(spans, counts), torch.tensor([[0.2, 0.2], [0.0, 0.25]]))
    torch.testing.assert_close(spans_from_rests(rest_shares(spans, counts), counts.float()), spans)
    with pytest.raises(ValueError, match="spans"):
        model(words, lengths, tokens_in, counts)

    seen, step = [], model.step
    model.step = lambda tokens, state: (seen.append(state.span.clone()), step(tokens, state))[1]
    search_tokens(model, words, lengths, TokenGenerationConfig(strategy="beam", width=2, max_length=12))
    _, context = model.initial_state(words, lengths)
    _, log_count, rests, _ = model.predict(context)
    torch.testing.assert_close(seen[0], spans_from_rests(rests, log_count.exp()))
    with pytest.raises(ConfigError, match="count_input"):
        TokenL2MConfig(vocab_size=9, codes=6, progress_input=True, span_input=True)


def test_motion_period_exact_cases():
    from m2l_l2m.models.phases import action_cycles, motion_period

    t = torch.arange(60.0)
    cycle = torch.stack([torch.sin(2 * torch.pi * t / 7.5), torch.cos(2 * torch.pi * t / 7.5)], dim=-1)
    frames = torch.zeros(4, 60, 2)
    frames[0] = cycle  # 8 cycles of 7.5 frames
    frames[1, 30:] = 1.0  # one step up: no cycle
    frames[2, :30] = cycle[:30]  # the cycle in a 30-frame motion, padded
    frames[3, 20:40] = cycle[:20]  # 2.7 cycles between rests
    lengths = torch.tensor([60, 60, 30, 60])
    period = motion_period(frames, lengths)
    torch.testing.assert_close(period[:3], torch.tensor([7.5, 0.0, 7.5]), atol=0.05, rtol=0)
    torch.testing.assert_close(motion_period(frames[3:], lengths[3:], torch.tensor([[20, 40]])),
                               torch.tensor([7.5]), atol=0.2, rtol=0)  # fmt: skip
    short = torch.zeros(1, 60, 2)
    short[0, :10] = cycle[:10]  # 1.3 cycles: too few to call it one
    assert motion_period(short, torch.tensor([10])).tolist() == [0.0]
    assert motion_period(torch.zeros(2, 3, 2), torch.tensor([3, 2])).tolist() == [0.0, 0.0]  # too short to tell
    cycles = action_cycles(torch.tensor([7.5, 0.0]), torch.tensor([[0.0, 15.0], [2.0, 9.0]]), stride=2)
    torch.testing.assert_close(cycles, torch.tensor([4.0, 0.0]))  # 30 frames of 7.5; none


def test_the_pace_head_outputs_cycles_and_its_loss():
    from m2l_l2m.models.phases import cycles_from_pace, pace_loss, paced_counts

    pace = torch.tensor([[2.0, 0.0], [-1.0, 0.0], [3.0, float(torch.tensor(4.0).log())]])
    spans = torch.tensor([[1.0, 7.0], [0.0, 8.0], [2.0, 10.0]])
    torch.testing.assert_close(cycles_from_pace(pace, spans), torch.tensor([6.0, 0.0, 2.0]))
    truth = torch.tensor([1.0, 0.0, 4.0])  # periods in codes, 0: none
    bce = torch.nn.functional.binary_cross_entropy_with_logits(pace[:, 0], torch.tensor([1.0, 0.0, 1.0]))
    torch.testing.assert_close(pace_loss(pace, truth), bce)  # both periods exact
    torch.testing.assert_close(pace_loss(pace, torch.tensor([2.0, 0.0, 4.0])) - bce,
                               torch.tensor(2.0).log() ** 2 / 2)  # fmt: skip
    # no motion with a cycle: the cross entropy alone, and the log period gets no (and no NaN) gradient
    still = pace.clone().requires_grad_()
    none = pace_loss(still, torch.zeros(3))
    none.backward()
    torch.testing.assert_close(none, torch.nn.functional.binary_cross_entropy_with_logits(pace[:, 0], torch.zeros(3)))
    assert torch.equal(still.grad[:, 1], torch.zeros(3))
    assert paced_counts(torch.tensor([3.0, 0.0]), torch.tensor([1.5, 2.5])).tolist() == [3, 2.5]


def test_with_the_pace_input_unnamed_sentences_run_at_the_pace_heads_period():
    model, vocab = _count_model(13, span_input=True, pace_input=True)
    words = torch.tensor([vocab.encode(["a", "waves"]) + [PAD_ID], vocab.encode(["a", "waves", "twice"])])
    lengths, counts = torch.tensor([4, 5]), torch.tensor([5, 4])
    spans, cycles = torch.tensor([[1.0, 4.0], [0.0, 3.0]]), torch.tensor([1.5, 0.7])
    tokens_in = torch.cat([torch.full((2, 1), SOS_ID), torch.randint(CODE_OFFSET, 9, (2, 5))], dim=1)
    out = model(words, lengths, tokens_in, counts, spans, cycles)
    assert out.pace.shape == (2, 2)
    state, _ = model.initial_state(words, lengths)
    state = model.decoder.with_totals(state, counts.float(), torch.tensor([1.5, 2.0]), spans)  # named wins
    full = torch.log_softmax(out.logits, -1)
    for t in range(tokens_in.shape[1]):
        lp, state = model.step(tokens_in[:, t], state)
        torch.testing.assert_close(lp, full[:, t], atol=1e-5, rtol=1e-5)
    with pytest.raises(ValueError, match="cycles"):
        model(words, lengths, tokens_in, counts, spans)

    head = model.pace[-1]
    with torch.no_grad():  # the pace head says: a cycle of 2 codes, whatever the sentence
        head.weight.zero_()
        head.bias.copy_(torch.tensor([5.0, float(torch.tensor(2.0).log())]))
    seen, step = [], model.step
    model.step = lambda tokens, state: (seen.append((state.counts.clone(), state.span.clone())), step(tokens, state))[1]
    search_tokens(model, words, lengths, TokenGenerationConfig(strategy="beam", width=1, max_length=12))
    named, span = seen[0]
    torch.testing.assert_close(named, torch.stack([(span[0, 1] - span[0, 0]) / 2, torch.tensor(2.0)]))
    with pytest.raises(ConfigError, match="span_input"):
        TokenL2MConfig(vocab_size=9, codes=6, progress_input=True, count_input=True, pace_input=True)


def test_the_pace_heads_error_reaches_the_sentence_encoder():
    from m2l_l2m.models.phases import pace_loss

    model, vocab = _count_model(14, span_input=True, pace_input=True)
    words = torch.tensor([vocab.encode(["a", "waves"])])
    _, context = model.initial_state(words, torch.tensor([2]))
    pace = model.predict(context)[3]
    pace_loss(pace, torch.tensor([3.0])).backward()
    assert any(p.grad is not None and bool(p.grad.abs().sum() > 0) for p in model.encoder.parameters())
    assert all(p.grad is not None for p in model.pace.parameters())


def test_the_retired_token_model_options_load_at_their_neutral_value_only():
    sizes = {"vocab_size": 9, "codes": 6}
    old = {"heads_encoder": False, "pace_detached": False, "guidance_dropout": 0.0}  # an older checkpoint's
    assert TokenL2MConfig.from_options(**sizes, **old) == TokenL2MConfig(**sizes)
    for key, value in {"heads_encoder": True, "pace_detached": True, "guidance_dropout": 0.1}.items():
        with pytest.raises(ConfigError, match=f"model.net.{key}={value!r} is retired"):
            TokenL2MConfig.from_options(**sizes, **{key: value})


def test_amplitude_draws_are_seeded_and_scaled_and_keep_each_first_motion():
    from m2l_l2m.decoding.token_generate import amplitude_draws

    a, b = amplitude_draws(1000, 5, 0.2, seed=3), amplitude_draws(1000, 5, 0.2, seed=3)
    assert a.shape == (5000,) and torch.equal(a, b) and not torch.equal(a, amplitude_draws(1000, 5, 0.2, seed=4))
    by_sentence = a.reshape(1000, 5)
    assert torch.equal(by_sentence[:, 0], torch.zeros(1000))  # the best motion keeps the predicted spread
    assert by_sentence[:, 1:].std().item() == pytest.approx(0.2, rel=0.05) and abs(by_sentence[:, 1:].mean()) < 0.02
    assert torch.equal(amplitude_draws(3, 2, 0.0, seed=0), torch.zeros(6))
    assert TokenGenerationConfig().spread_draw == 0.0
    with pytest.raises(ConfigError, match="spread_draw"):
        TokenGenerationConfig(spread_draw=-0.1)
