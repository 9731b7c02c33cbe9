"""Input feeding (Luong et al. 2015, section 3.3): each decoder step also reads the attended encoder
outputs of the step before, so the recurrent state knows where the decoder has looked already
(what it has described), not only the words it wrote. Teacher forcing then runs the stacked GRU one
step at a time; decoding (:meth:`~m2l_l2m.models.m2l.WordDecoder.step`) keeps the fed vector in
its state.
"""

from __future__ import annotations

import torch
from torch import nn

from m2l_l2m.models.attention import Attention, Memory


def input_fed_layers(
    layers: nn.ModuleList, dropout: nn.Module, attention: Attention, step_input: torch.Tensor,
    state: torch.Tensor, memory: Memory,
) -> tuple[list[torch.Tensor], torch.Tensor, torch.Tensor, torch.Tensor]:  # fmt: skip
    """Run the stacked GRU over ``step_input`` [B, L, I] (every step's input but the fed vector), the
    attended outputs [B, C] of step t-1 appended to step t's input (zeros at step 0).

    :param state: [layers, B, units] initial hidden states.
    :return: (each layer's outputs [B, L, units] after dropout, the new state [layers, B, units],
        the attended outputs [B, L, C] and the attention weights [B, L, T]).
    """
    b, steps, _ = step_input.shape
    fed = step_input.new_zeros(b, memory.values.shape[-1])
    hidden = list(state.unbind(0))
    outputs: list[list[torch.Tensor]] = [[] for _ in layers]
    attended, weights = [], []
    for t in range(steps):
        x_t = torch.cat([step_input[:, t], fed], dim=-1)
        below = None
        for i, layer in enumerate(layers):
            x = x_t if below is None else torch.cat([x_t, below], dim=-1)
            out, h = layer(x.unsqueeze(1), hidden[i].unsqueeze(0))
            hidden[i] = h.squeeze(0)
            below = dropout(out.squeeze(1))
            outputs[i].append(below)
        fed, w = attention(below, memory.keys, memory.values, memory.mask)
        attended.append(fed)
        weights.append(w)
    return ([torch.stack(o, dim=1) for o in outputs], torch.stack(hidden), torch.stack(attended, dim=1),
            torch.stack(weights, dim=1))  # fmt: skip
