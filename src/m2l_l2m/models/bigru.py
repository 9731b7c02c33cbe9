"""A bidirectional ``nn.GRU`` over a padded batch of variable lengths, without packing.

``pack_padded_sequence`` gives the exact result, but on CPU its backward pass grows faster than the
length (one slice per step and batch size): a 2 x 2 x 64 encoder over 240 frames of 128 motions
takes 10.5 s forward and backward packed, 1.1 s over the padded tensor (``m2l bench train``;
docs/performance.md). The same result without packing: the forward direction runs over the padded
batch (padding comes after every real step, so it never reaches one), the backward direction over
each row reversed within its own length (the padding again after the real steps), its outputs
reversed back. Each layer and direction runs the module's own weights through a single-layer GRU
(``torch.func.functional_call``), so checkpoints and ``state_dict`` keys stay those of ``nn.GRU``.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.func import functional_call

from m2l_l2m.models.gru import reverse_padded

_WEIGHTS = ("weight_ih", "weight_hh", "bias_ih", "bias_hh")


def _direction(rnn: nn.GRU, layer: int, suffix: str, inputs: torch.Tensor) -> torch.Tensor:
    """One layer and direction of ``rnn`` over [B, T, D] from a zero state: outputs [B, T, H]."""
    weights = {f"{name}_l0": getattr(rnn, f"{name}_l{layer}{suffix}") for name in _WEIGHTS}
    # a weightless single-layer GRU (meta device) that runs on the weights passed in
    single = nn.GRU(inputs.shape[-1], rnn.hidden_size, batch_first=True, device="meta")
    outputs, _ = functional_call(single, weights, (inputs,))
    return outputs


def bidirectional_gru(rnn: nn.GRU, inputs: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """What ``rnn(pack_padded_sequence(inputs, lengths))`` computes, from zero initial states.

    :param rnn: a bidirectional, ``batch_first`` GRU with biases (dropout between layers is applied
        as ``nn.GRU`` applies it: in training, to every layer's outputs but the last).
    :param inputs: [B, T, D] padded. :param lengths: [B] true lengths, each in 1..T.
    :return: (outputs [B, T, 2H], the top layer's forward and backward outputs, zeros past each end;
        h_n [layers * 2, B, H], each layer's final forward and backward states, as ``nn.GRU``'s).
    """
    if not (rnn.bidirectional and rnn.batch_first and rnn.bias):
        raise ValueError("bidirectional_gru needs a bidirectional, batch_first GRU with biases")
    b, t = inputs.shape[:2]
    lengths = lengths.to(inputs.device)
    last = (lengths - 1).view(b, 1, 1).expand(b, 1, rnn.hidden_size)
    real = (torch.arange(t, device=inputs.device).unsqueeze(0) < lengths.unsqueeze(1)).unsqueeze(-1)  # [B, T, 1]
    layer_in, finals = inputs, []
    for layer in range(rnn.num_layers):
        forward = _direction(rnn, layer, "", layer_in)
        backward = reverse_padded(_direction(rnn, layer, "_reverse", reverse_padded(layer_in, lengths)), lengths)
        finals += [forward.gather(1, last).squeeze(1), backward[:, 0]]
        layer_in = torch.cat([forward, backward], dim=-1)
        if layer < rnn.num_layers - 1 and rnn.training and rnn.dropout > 0:
            layer_in = nn.functional.dropout(layer_in, rnn.dropout, training=True)
    return layer_in * real, torch.stack(finals)
