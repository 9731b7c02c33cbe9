"""A layer-normalised GRU (Ba, Kiros, Hinton 2016), stackable and bidirectional.

Layer normalisation is applied to the input projection and to the recurrent projection of each
gate separately: r, z = sigmoid(LN(W_x x) + LN(W_h h)), n = tanh(LN(W_xn x) + r * LN(W_hn h)),
h' = (1 - z) * n + z * h. Speed: the input projections of all gates and all time steps are one
matrix product (and one layer norm); only the recurrent part runs step by step.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F


def ln_gru_step(
    gi: torch.Tensor, h: torch.Tensor, weight_hh: torch.Tensor, ln_weight: torch.Tensor, ln_bias: torch.Tensor,
    eps: float,
) -> torch.Tensor:  # fmt: skip
    """One layer-normalised GRU step: projected inputs ``gi`` [N, 3H], state ``h`` [N, H], recurrent
    weights [3H, H] and the recurrent layer norms' [3, H] scale and shift -> the next state [N, H]."""
    hidden = h.shape[-1]
    gh = h @ weight_hh.t()
    gh = F.layer_norm(gh.reshape(-1, 3, hidden), (hidden,), eps=eps)
    gh = torch.addcmul(ln_bias, gh, ln_weight).reshape(-1, 3 * hidden)
    i_r, i_z, i_n = gi.chunk(3, -1)
    h_r, h_z, h_n = gh.chunk(3, -1)
    r = torch.sigmoid(i_r + h_r)
    z = torch.sigmoid(i_z + h_z)
    n = torch.tanh(i_n + r * h_n)
    return n + z * (h - n)


_COMPILED_STEP = None


def compiled_ln_gru_step():  # noqa: ANN201
    """:func:`ln_gru_step` through ``torch.compile`` (inductor: the layer norm and the gates fused
    into one kernel around the matmul), shared by all cells (the weights are arguments).

    The first call compiles for its shapes (seconds to a minute on a CPU, with the system's C++
    compiler); a second shape compiles once more, for any size (torch's automatic dynamic shapes).
    Shapes fixed from the start matter: compiled for dynamic shapes at once, the step ran 1.2x
    slower than eager in training and 2x in generation on the 2-core machine (docs/benchmarks.md "Benchmarks").
    """
    global _COMPILED_STEP
    if _COMPILED_STEP is None:
        _COMPILED_STEP = torch.compile(ln_gru_step)
    return _COMPILED_STEP


class LayerNormGRUCell(nn.Module):
    """One layer-normalised GRU layer in one direction; weights fused over the three gates (r, z, n).

    :param compiled: run the recurrent step through :func:`compiled_ln_gru_step` (``model.net.compile``).
    """

    def __init__(self, input_size: int, hidden_size: int, eps: float = 1e-5, compiled: bool = False) -> None:
        super().__init__()
        self.input_size, self.hidden_size, self.eps = input_size, hidden_size, eps
        self.compiled = compiled
        self.weight_ih = nn.Parameter(torch.empty(3 * hidden_size, input_size))
        self.weight_hh = nn.Parameter(torch.empty(3 * hidden_size, hidden_size))
        self.ln_ih_weight = nn.Parameter(torch.ones(3, hidden_size))
        self.ln_ih_bias = nn.Parameter(torch.zeros(3, hidden_size))
        self.ln_hh_weight = nn.Parameter(torch.ones(3, hidden_size))
        self.ln_hh_bias = nn.Parameter(torch.zeros(3, hidden_size))
        bound = hidden_size**-0.5
        nn.init.uniform_(self.weight_ih, -bound, bound)
        nn.init.uniform_(self.weight_hh, -bound, bound)

    def _norm(self, x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
        """Layer norm of each gate's block: [..., 3H] -> [..., 3H] (torch's fused kernel, gate-wise affine)."""
        shape = x.shape
        x = F.layer_norm(x.reshape(*shape[:-1], 3, self.hidden_size), (self.hidden_size,), eps=self.eps)
        return torch.addcmul(bias, x, weight).reshape(shape)

    def project_inputs(self, x: torch.Tensor) -> torch.Tensor:
        """Normalised input projections of a whole sequence at once: [..., in] -> [..., 3H]."""
        return self._norm(x @ self.weight_ih.t(), self.ln_ih_weight, self.ln_ih_bias)

    def partial_projection(self, x: torch.Tensor, start: int) -> torch.Tensor:
        """The share of the input projection that input columns ``start .. start + k`` hold, for
        ``x`` [..., k] (not normalised): a caller that holds parts of the input apart (a context
        projected once for a whole search) adds the shares and calls :meth:`step_projected`."""
        return x @ self.weight_ih[:, start : start + x.shape[-1]].t()

    def step_projected(self, projection: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        """One step from the summed input projection [N, 3H] (before its layer norm) and state [N, H]."""
        return self.step(self._norm(projection, self.ln_ih_weight, self.ln_ih_bias), h)

    def step(self, gi: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        """One step from projected inputs ``gi`` [N, 3H] and state ``h`` [N, H] to the next state [N, H]."""
        step = compiled_ln_gru_step() if self.compiled else ln_gru_step
        return step(gi, h, self.weight_hh, self.ln_hh_weight, self.ln_hh_bias, self.eps)

    def forward(
        self, x: torch.Tensor, h0: torch.Tensor | None = None, lengths: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Run over a sequence.

        :param x: [B, T, in]; :param h0: [B, H] (zeros when None).
        :param lengths: [B] true lengths; the state stops changing after each end.
        :return: (outputs [B, T, H], zero after each end; final state [B, H] at each true end).
        """
        b, steps, _ = x.shape
        h = x.new_zeros(b, self.hidden_size) if h0 is None else h0
        # unbind, not gi[:, t]: the backward of each slice would fill a whole [B, T, 3H] zero tensor
        gi = self.project_inputs(x).unbind(1)
        outputs = []
        for t in range(steps):
            h_new = self.step(gi[t], h)
            if lengths is not None:
                alive = (t < lengths).unsqueeze(1)
                h_new = torch.where(alive, h_new, h)
                outputs.append(h_new * alive)
            else:
                outputs.append(h_new)
            h = h_new
        return torch.stack(outputs, 1), h


def set_compiled(module: nn.Module, compiled: bool) -> None:
    """Switch every :class:`LayerNormGRUCell` inside ``module`` to the compiled or the eager step."""
    for cell in module.modules():
        if isinstance(cell, LayerNormGRUCell):
            cell.compiled = compiled


def reverse_padded(x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Reverse each sequence of [B, T, F] within its own length (the padding stays at the end)."""
    steps = x.shape[1]
    t = torch.arange(steps, device=x.device)[None, :]
    index = torch.where(t < lengths[:, None], lengths[:, None] - 1 - t, t)
    return x.gather(1, index[..., None].expand_as(x))


class LayerNormBiGRU(nn.Module):
    """Stacked bidirectional layer-normalised GRU; both directions' outputs concatenated between layers."""

    def __init__(
        self, input_size: int, hidden_size: int, num_layers: int = 2, dropout: float = 0.0, compiled: bool = False
    ) -> None:
        super().__init__()
        self.forward_cells = nn.ModuleList()
        self.backward_cells = nn.ModuleList()
        for i in range(num_layers):
            size = input_size if i == 0 else 2 * hidden_size
            self.forward_cells.append(LayerNormGRUCell(size, hidden_size, compiled=compiled))
            self.backward_cells.append(LayerNormGRUCell(size, hidden_size, compiled=compiled))
        self.dropout = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """:param x: [B, T, in]; :param lengths: [B].
        :return: (top-layer outputs [B, T, 2H], context [B, 2H]: the top layer's final forward state
            at each true end and final backward state, which has read back to the first step)."""
        lengths = lengths.to(x.device)
        out, h_f, h_b = x, None, None
        for i, (fwd, bwd) in enumerate(zip(self.forward_cells, self.backward_cells)):
            if i > 0:
                out = self.dropout(out)
            y_f, h_f = fwd(out, lengths=lengths)
            y_b, h_b = bwd(reverse_padded(out, lengths), lengths=lengths)
            out = torch.cat([y_f, reverse_padded(y_b, lengths)], dim=-1)
        return out, torch.cat([h_f, h_b], dim=-1)
