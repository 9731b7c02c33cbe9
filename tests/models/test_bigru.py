"""The bidirectional GRU without packing computes what the packed ``nn.GRU`` computes."""

import pytest
import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from m2l_l2m.models.bigru import bidirectional_gru


def _packed(rnn: nn.GRU, x: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    outputs, h_n = rnn(pack_padded_sequence(x, lengths, batch_first=True, enforce_sorted=False))
    outputs, _ = pad_packed_sequence(outputs, batch_first=True, total_length=x.shape[1])
    return outputs, h_n


@pytest.mark.parametrize("layers", [1, 2, 3])
def test_equals_the_packed_gru_outputs_states_and_gradients(layers: int) -> None:
    torch.manual_seed(layers)
    rnn = nn.GRU(5, 7, num_layers=layers, bidirectional=True, batch_first=True, dropout=0.3).eval()
    lengths = torch.tensor([9, 1, 4, 9, 6])
    x = torch.randn(5, 9, 5)
    ref_out, ref_h = _packed(rnn, x, lengths)
    out, h = bidirectional_gru(rnn, x, lengths)
    assert out.shape == (5, 9, 14) and h.shape == (2 * layers, 5, 7)
    torch.testing.assert_close(out, ref_out)  # zeros past each end, as pad_packed_sequence gives
    torch.testing.assert_close(h, ref_h)

    grads = []
    for run in (_packed, bidirectional_gru):
        rnn.zero_grad()
        run(rnn, x, lengths)[1].pow(2).sum().backward()
        grads.append([p.grad.clone() for p in rnn.parameters()])
    for ours, theirs in zip(*grads, strict=True):
        torch.testing.assert_close(ours, theirs)


def test_padding_never_reaches_a_real_step() -> None:
    torch.manual_seed(0)
    rnn = nn.GRU(3, 4, num_layers=2, bidirectional=True, batch_first=True).eval()
    x = torch.randn(2, 6, 3)
    noisy = x.clone()
    noisy[0, 3:] = 1e3  # row 0 has 3 real steps
    lengths = torch.tensor([3, 6])
    out, h = bidirectional_gru(rnn, x, lengths)
    out_noisy, h_noisy = bidirectional_gru(rnn, noisy, lengths)
    torch.testing.assert_close(out, out_noisy)
    torch.testing.assert_close(h, h_noisy)


def test_a_unidirectional_gru_is_refused() -> None:
    with pytest.raises(ValueError, match="bidirectional"):
        bidirectional_gru(nn.GRU(3, 4, batch_first=True), torch.zeros(1, 2, 3), torch.tensor([2]))
