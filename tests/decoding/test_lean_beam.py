"""The lean beam search (first step once per input, finished inputs dropped) gives the plain search's results."""

import pytest
import torch

from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID
from m2l_l2m.decoding.beam_search import beam_search
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.models.decoding_state import reorder_state
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage


def _case(seed: int):
    torch.manual_seed(seed)
    model = MotionToLanguage(M2LConfig(vocab_size=20, encoder_units=8, decoder_units=16, embedding_size=8)).eval()
    with torch.no_grad():
        model.decoder.output.bias[EOS_ID] += float(seed % 4)  # from hypotheses that rarely end to quick ends
    g = torch.Generator().manual_seed(seed)
    b = 1 + seed % 7
    lengths = torch.randint(2, 9, (b,), generator=g)
    return model, torch.randn(b, int(lengths.max()), 45, generator=g), lengths


@pytest.mark.parametrize("seed", range(12))
def test_lean_and_plain_searches_give_identical_hypotheses(seed: int):
    model, motion, lengths = _case(seed)
    width = 1 + seed % 5
    with torch.no_grad():
        state = model.initial_state(motion, lengths)
        args = (model.step, reorder_state, state, motion.shape[0], width, 12, SOS_ID, EOS_ID, PAD_ID)
        lean, plain = lean_beam_search(*args), beam_search(*args)
    assert torch.equal(lean.tokens, plain.tokens)
    assert torch.equal(lean.lengths, plain.lengths) and torch.equal(lean.finished, plain.finished)
    torch.testing.assert_close(lean.scores, plain.scores, atol=1e-5, rtol=1e-5)


def test_lean_search_runs_the_first_step_once_per_input_and_drops_finished_hypotheses():
    # input 0 ends at once (EOS certain after SOS), input 1 only at the maximum length
    vocab = 6

    def step(tokens: torch.Tensor, state: torch.Tensor):
        rows.append(int(tokens.shape[0]))
        lp = torch.full((tokens.shape[0], vocab), -5.0)
        lp[:, 3:] = torch.tensor([-0.1, -0.2, -0.3])
        lp[state == 0, EOS_ID] = 0.0
        return lp.log_softmax(-1), state

    def reorder(state: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
        return state[index]

    state = torch.tensor([0, 1])
    rows: list[int] = []
    lean = lean_beam_search(step, reorder, state, 2, 2, 5, SOS_ID, EOS_ID, PAD_ID)
    lean_rows, rows = rows, []
    plain = beam_search(step, reorder, state, 2, 2, 5, SOS_ID, EOS_ID, PAD_ID)
    assert torch.equal(lean.tokens, plain.tokens) and torch.equal(lean.scores, plain.scores)
    assert rows == [4, 4, 4, 4, 4]  # B*W rows at every step
    # one row per input at the first step; then the live rows: input 0 keeps one hypothesis after
    # its first step (the other ended), which ends at the second; input 1's two never end
    assert lean_rows == [2, 3, 2, 2, 2]
    assert lean.finished[0].all() and not lean.finished[1].any()
