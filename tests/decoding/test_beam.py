import pytest
import torch
from oracles import beam_search_reference

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.beam_search import beam_search
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import beam_describe
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage


def _model(seed: int, vocab: int = 12) -> MotionToLanguage:
    torch.manual_seed(seed)
    model = MotionToLanguage(M2LConfig(vocab_size=vocab, encoder_units=8, decoder_units=16, embedding_size=8))
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += 1.5  # so that hypotheses end inside max_length
    return model.eval()


def _inputs(seed: int, b: int = 4):
    g = torch.Generator().manual_seed(seed)
    lengths = torch.randint(2, 9, (b,), generator=g)
    return torch.randn(b, int(lengths.max()), 45, generator=g), lengths


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_equals_per_example(seed: int):
    model = _model(seed)
    motion, lengths = _inputs(seed)
    cfg = DescriptionConfig(width=4, max_length=8)
    a = beam_describe(model, motion, lengths, cfg)
    b = beam_describe(model, motion, lengths, cfg, search=beam_search_reference)
    assert torch.equal(a.tokens, b.tokens)
    assert torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-5, rtol=1e-5)


def test_width_one_is_greedy():
    model = _model(3)
    motion, lengths = _inputs(3)
    result = beam_describe(model, motion, lengths, DescriptionConfig(width=1, max_length=10))
    state = model.initial_state(motion, lengths)
    last = torch.full((4,), SOS_ID)
    greedy, done = [], torch.zeros(4, dtype=torch.bool)
    for _ in range(10):
        lp, state = model.step(last, state)
        lp[:, [PAD_ID, SOS_ID]] = float("-inf")
        last = torch.where(done, torch.full_like(last, PAD_ID), lp.argmax(-1))
        greedy.append(last)
        done |= last == EOS_ID
        if done.all():
            break
    assert torch.equal(result.tokens[:, 0], torch.stack(greedy, 1))


def test_scores_are_teacher_forced_log_likelihoods_sorted_and_ended():
    model = _model(4)
    motion, lengths = _inputs(4)
    result = beam_describe(model, motion, lengths, DescriptionConfig(width=5, max_length=7))
    assert result.tokens.shape[:2] == (4, 5)
    assert (result.scores[:, :-1] >= result.scores[:, 1:]).all()
    for i in range(4):
        for k in range(5):
            n = int(result.lengths[i, k])
            seq = result.tokens[i, k, :n]
            assert seq[-1] == EOS_ID or n == 7
            assert bool(result.finished[i, k]) == (seq[-1] == EOS_ID)
            assert (seq[:-1] != EOS_ID).all() and (result.tokens[i, k, n:] == PAD_ID).all()
            words_in = torch.cat([torch.tensor([SOS_ID]), seq[:-1]])[None]
            lp = torch.log_softmax(model(motion[i : i + 1], lengths[i : i + 1], words_in), -1)[0]
            assert lp.gather(1, seq[:, None]).sum().item() == pytest.approx(result.scores[i, k].item(), abs=1e-4)


def test_scripted_probabilities_give_the_known_best_sequences():
    # vocabulary: 0 PAD, 1 SOS, 2 EOS, 3 a, 4 b. p(a)=.5 p(b)=.3 p(EOS)=.2 at step one, then EOS certain-ish.
    table = {SOS_ID: [0.0, 0.0, 0.2, 0.5, 0.3], 3: [0.0, 0.0, 0.9, 0.05, 0.05], 4: [0.0, 0.0, 0.6, 0.2, 0.2]}

    def step(tokens, state):
        probs = torch.tensor([table.get(int(t), table[3]) for t in tokens])
        return probs.clamp_min(1e-12).log(), state

    def reorder(state, index):
        return state[index]

    result = beam_search(step, reorder, torch.zeros(1), 1, 3, 4, SOS_ID, EOS_ID)
    expected = sorted([0.5 * 0.9, 0.3 * 0.6, 0.2], reverse=True)
    torch.testing.assert_close(result.scores[0].exp(), torch.tensor(expected))
    assert result.tokens[0, 0, :2].tolist() == [3, EOS_ID]
    assert result.tokens[0, 1, :1].tolist() == [EOS_ID]
    ref = beam_search_reference(step, reorder, torch.zeros(1), 1, 3, 4, SOS_ID, EOS_ID)
    assert torch.equal(ref.tokens, result.tokens)


def test_length_penalty_reorders_towards_longer_hypotheses():
    table = {SOS_ID: [0.0, 0.0, 0.45, 0.55, 0.0], 3: [0.0, 0.0, 0.8, 0.2, 0.0]}

    def step(tokens, state):
        return torch.tensor([table.get(int(t), table[3]) for t in tokens]).clamp_min(1e-12).log(), state

    plain = beam_search(step, lambda s, i: s[i], torch.zeros(1), 1, 2, 3, SOS_ID, EOS_ID)
    assert plain.lengths[0, 0] == 1  # EOS alone: 0.45 > 0.55 * 0.8
    penalised = beam_search(step, lambda s, i: s[i], torch.zeros(1), 1, 2, 3, SOS_ID, EOS_ID, length_penalty=2.0)
    assert penalised.lengths[0, 0] == 2


@pytest.mark.parametrize("search", [beam_search, lean_beam_search])
def test_bad_arguments(search):
    with pytest.raises(ValueError, match="positive"):
        search(lambda t, s: (t, s), lambda s, i: s, torch.zeros(1), 1, 0, 5, SOS_ID, EOS_ID)


def test_a_bad_decoding_setting_is_refused_naming_the_key():
    with pytest.raises(ValueError, match="model.decoding.width must be an integer >= 1, got 0"):
        DescriptionConfig(width=0)
    with pytest.raises(ValueError, match="unknown model.decoding key.s. widht"):
        DescriptionConfig.from_dict({"widht": 3})
