"""samples_log_likelihood: the mixture's log density of S samples per row by one batched product."""

import torch

from m2l_l2m.models.mdn import MixtureParams, joint_log_likelihood, samples_log_likelihood


def _params(n: int, k: int, j: int, seed: int) -> MixtureParams:
    g = torch.Generator().manual_seed(seed)
    scales = torch.nn.functional.softplus(torch.randn(n, k, j, generator=g) - 3.0) + 1e-3  # some near 1e-3
    return MixtureParams(torch.log_softmax(torch.randn(n, k, generator=g), -1), torch.randn(n, k, j, generator=g),
                         scales, torch.zeros(n))  # fmt: skip


def test_equals_the_direct_sum_and_is_closer_to_float64_than_it():
    params = _params(6, 5, 44, 0)
    g = torch.Generator().manual_seed(1)
    # samples of component 0 (where the expansion cancels most) and far ones
    near = params.means[:, :1] + params.scales[:, :1] * torch.randn(6, 7, 44, generator=g)
    far = 3 * torch.randn(6, 3, 44, generator=g)
    samples = torch.cat([near, far], 1)
    got = samples_log_likelihood(params, samples)
    direct = joint_log_likelihood(params.unsqueeze(1), samples)
    exact = joint_log_likelihood(
        MixtureParams(*(t.double() for t in (params.log_weights, params.means, params.scales, params.active_logit)))
        .unsqueeze(1), samples.double())  # fmt: skip
    assert got.shape == (6, 10) and got.dtype == torch.float32
    torch.testing.assert_close(got, direct, atol=2e-3, rtol=1e-5)
    assert (got.double() - exact).abs().max() <= (direct.double() - exact).abs().max()
    assert bool((got[:, :7] > got[:, 7:].max()).all())  # the near samples are far likelier


def test_one_component_one_dimension_is_the_gaussian_log_density():
    params = MixtureParams(torch.zeros(1, 1), torch.tensor([[[0.5]]]), torch.tensor([[[2.0]]]), torch.zeros(1))
    x = torch.tensor([[[1.5], [0.5]]])
    expected = torch.distributions.Normal(0.5, 2.0).log_prob(x[0, :, 0])
    torch.testing.assert_close(samples_log_likelihood(params, x)[0], expected)
