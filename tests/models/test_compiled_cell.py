"""``model.net.compile=true``: the compiled layer-normalised GRU step equals the eager one."""

import pytest
import torch

from m2l_l2m.models.gru import LayerNormGRUCell

pytestmark = pytest.mark.slow  # torch.compile of the cell: 35-40 s on the 2-core machine, for an option that is off


@pytest.fixture(scope="module")
def cells():
    torch.manual_seed(0)
    eager = LayerNormGRUCell(7, 16)
    with torch.no_grad():  # non-trivial layer-norm affine parameters
        for p in (eager.ln_hh_weight, eager.ln_hh_bias, eager.ln_ih_weight, eager.ln_ih_bias):
            p.add_(torch.randn_like(p) * 0.3)
    compiled = LayerNormGRUCell(7, 16, compiled=True)
    compiled.load_state_dict(eager.state_dict())
    return eager, compiled


def test_compiled_cell_equals_eager_forward_and_gradients(cells):
    eager, compiled = cells
    x, lengths = torch.randn(5, 6, 7), torch.tensor([6, 3, 1, 6, 2])
    outputs = []
    for cell in (eager, compiled):
        cell.zero_grad()
        y, h = cell(x, lengths=lengths)
        (y.square().mean() + h.sum()).backward()
        outputs.append((y.detach(), h.detach(), cell.weight_hh.grad.clone(), cell.ln_hh_weight.grad.clone()))
    for a, b in zip(*outputs):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


def test_compiled_step_takes_other_batch_sizes_without_differing(cells):
    eager, compiled = cells
    with torch.no_grad():
        for n in (1, 3, 11):
            gi, h = torch.randn(n, 48), torch.randn(n, 16)
            torch.testing.assert_close(compiled.step(gi, h), eager.step(gi, h), atol=1e-5, rtol=1e-5)
