"""Mixture-density output (paper section 4.3): K diagonal Gaussians over the joints plus a Bernoulli
active flag, its two losses, log likelihoods of frames, and sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

from m2l_l2m.errors import ConfigError

LOG_2PI = math.log(2.0 * math.pi)


@dataclass
class MixtureParams:
    """Per step: K component log-weights [..., K], means and scales [..., K, J], active logit [...]."""

    log_weights: torch.Tensor
    means: torch.Tensor
    scales: torch.Tensor
    active_logit: torch.Tensor

    def first_steps(self, steps: int) -> MixtureParams:
        """The first ``steps`` entries of a [B, T] leading shape: [B, steps]."""
        return MixtureParams(self.log_weights[:, :steps], self.means[:, :steps], self.scales[:, :steps],
                             self.active_logit[:, :steps])  # fmt: skip

    def unsqueeze(self, dim: int) -> MixtureParams:
        """Insert a dimension in the leading shape (e.g. to broadcast over samples)."""
        return MixtureParams(self.log_weights.unsqueeze(dim), self.means.unsqueeze(dim),
                             self.scales.unsqueeze(dim), self.active_logit.unsqueeze(dim))  # fmt: skip


class MixtureDensityHead(nn.Module):
    """Linear layer to [K weights, K*J means, K*J scales, 1 active logit] = K*(2J+1)+1 outputs.

    Scales are softplus plus ``min_scale``, so that no component collapses to a point.
    """

    def __init__(self, input_size: int, joints: int = 44, components: int = 20, min_scale: float = 1e-3) -> None:
        super().__init__()
        self.joints, self.components, self.min_scale = joints, components, min_scale
        self.linear = nn.Linear(input_size, components * (2 * joints + 1) + 1)

    def forward(self, x: torch.Tensor) -> MixtureParams:
        """[..., input] -> mixture parameters with leading shape [...]."""
        k, j = self.components, self.joints
        out = self.linear(x)
        lead = out.shape[:-1]
        weights, means, scales, active = out.split([k, k * j, k * j, 1], dim=-1)
        return MixtureParams(
            log_weights=F.log_softmax(weights, dim=-1),
            means=means.reshape(*lead, k, j),
            scales=F.softplus(scales.reshape(*lead, k, j)) + self.min_scale,
            active_logit=active[..., 0],
        )


def component_log_densities(
    params: MixtureParams, joints: torch.Tensor, dim_mask: torch.Tensor | None = None, beta: float = 0.0
) -> torch.Tensor:
    """log N(x | mu_k, sigma_k) per component: joints [..., J] -> [..., K] (a sum of logs, never a product).

    :param dim_mask: [..., J] 0/1: the marginal over the dimensions kept (a diagonal Gaussian's
        marginal drops the others), for steps of several frames that end inside the motion's last step.
    :param beta: each dimension's term times sigma^(2 beta), the factor without gradient (the
        beta-NLL of Seitzer et al. 2022): a training loss only; 0 is the log density.
    """
    z = (joints.unsqueeze(-2) - params.means) / params.scales
    per_dim = -0.5 * (z * z + LOG_2PI) - torch.log(params.scales)
    if beta:
        per_dim = per_dim * params.scales.detach().pow(2 * beta)
    if dim_mask is not None:
        per_dim = per_dim * dim_mask.unsqueeze(-2).to(per_dim.dtype)
    return per_dim.sum(-1)


def tempered(params: MixtureParams, temperature: float, sigma_scale: float = 1.0) -> MixtureParams:
    """The mixture sharpened (temperature < 1) or flattened: weights ~ alpha_k^(1/tau), scales * tau;
    then the scales alone multiplied by ``sigma_scale`` (the component is drawn as before, its noise shrunk).

    Graves (2013) "biased sampling" in a temperature form; 1.0 and 1.0 return ``params`` unchanged.
    """
    if temperature <= 0:
        raise ConfigError(f"generation.temperature must be positive, got {temperature}")
    if sigma_scale <= 0:
        raise ConfigError(f"generation.sigma_scale must be positive, got {sigma_scale}")
    if temperature == 1.0 and sigma_scale == 1.0:
        return params
    return MixtureParams(
        log_weights=F.log_softmax(params.log_weights / temperature, dim=-1),
        means=params.means,
        scales=params.scales * (temperature * sigma_scale),
        active_logit=params.active_logit,
    )


def joint_log_likelihood(params: MixtureParams, joints: torch.Tensor) -> torch.Tensor:
    """Exact log of the mixture density, by log-sum-exp: [..., J] -> [...]."""
    return torch.logsumexp(params.log_weights + component_log_densities(params, joints), dim=-1)


def samples_log_likelihood(params: MixtureParams, samples: torch.Tensor) -> torch.Tensor:
    """The exact log mixture density of S samples per row, as :func:`joint_log_likelihood` with the
    parameters broadcast over the samples, with less work: [N, S, J] -> [N, S].

    The Gaussians' quadratic forms expand to sum_j a_kj x_j^2 - 2 a_kj mu_kj x_j + a_kj mu_kj^2
    (a = 1 / sigma^2): two batched products [N, S, J] x [N, J, K] (x^2 against a, x against a mu)
    instead of element-wise work on [N, S, K, J]. The products are in float64, where the expansion's
    cancellation (x near mu with a small sigma) costs nothing measurable: closer to the float64
    direct sum than the float32 direct sum is (``tests/models/test_mdn_samples.py``). The log of
    the scales is taken in float32 (its rounding, 1e-7 of each term, is far below the float32 result's).

    :param params: leading shape [N] (means and scales [N, K, J]).
    """
    means = params.means.double()
    precision = params.scales.double().pow(-2)  # [N, K, J]
    weighted_means = means * precision
    x = samples.double()
    # x^2 . a - 2 x . (a mu), each [N, S, K]
    quadratic = torch.baddbmm(torch.bmm(x * x, precision.transpose(1, 2)), x, weighted_means.transpose(1, 2),
                              alpha=-2.0)  # fmt: skip
    offset = (means * weighted_means).sum(-1)  # sum_j a mu^2: [N, K]
    joints = means.shape[-1]
    log_scales = params.scales.log().sum(-1, dtype=torch.float64)
    constant = params.log_weights.double() - log_scales - 0.5 * joints * LOG_2PI - 0.5 * offset  # [N, K]
    return torch.logsumexp(constant.unsqueeze(1) - 0.5 * quadratic, dim=-1).to(samples.dtype)


def flag_log_likelihood(params: MixtureParams, flag: torch.Tensor) -> torch.Tensor:
    """log Bernoulli(flag | p) of 0/1 flags [...] (broadcasting, stable for any logit)."""
    logit = params.active_logit
    return flag * F.logsigmoid(logit) + (1 - flag) * F.logsigmoid(-logit)


def frame_log_likelihood(params: MixtureParams, frames: torch.Tensor) -> torch.Tensor:
    """log p(frame) of frames [..., J+1] (joints then the 0/1 flag): mixture plus Bernoulli, [...]."""
    return joint_log_likelihood(params, frames[..., :-1]) + flag_log_likelihood(params, frames[..., -1])


def mdn_loss(
    params: MixtureParams,
    targets: torch.Tensor,
    joint_mask: torch.Tensor,
    flag_mask: torch.Tensor,
    kind: str = "surrogate",
    frames_per_step: int = 1,
    beta: float = 0.0,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean joint loss over ``joint_mask`` and mean flag cross entropy over ``flag_mask``.

    :param targets: [B, T, J+1]; :param flag_mask: [B, T] bool.
    :param joint_mask: [B, T] bool, or [B, T, J] per dimension (steps of r frames: the joint loss is
        then per real frame, ``frames_per_step`` = r frames of J/r joints each).
    :param kind: ``surrogate`` (the paper's L~: -sum_k alpha_k log N_k) or ``exact`` (-log sum_k alpha_k N_k).
    :param beta: with ``surrogate``, each dimension's term weighted by sigma^(2 beta) without gradient
        (beta-NLL, Seitzer et al. 2022: where a broad sigma hedges, the gradient reaching the mean,
        scaled by 1 / sigma^2, is given back a factor sigma^(2 beta)); 0: the paper's loss.
    :return: (joint loss per active frame, flag loss), scalars.
    """
    if beta and kind != "surrogate":
        raise ConfigError(f"model.beta_nll needs model.loss=surrogate, got {kind!r}")
    dim_mask = joint_mask if joint_mask.dim() == targets.dim() else None
    log_densities = component_log_densities(params, targets[..., :-1], dim_mask, beta)
    if kind == "surrogate":
        per_step = -(params.log_weights.exp() * log_densities).sum(-1)
    elif kind == "exact":
        per_step = -torch.logsumexp(params.log_weights + log_densities, dim=-1)
    else:
        raise ConfigError(f"model.loss must be 'surrogate' or 'exact', got {kind!r}")
    flag = F.binary_cross_entropy_with_logits(params.active_logit, targets[..., -1], reduction="none")
    if dim_mask is not None:
        joint_loss = per_step.sum() / (dim_mask.sum() * frames_per_step / dim_mask.shape[-1]).clamp(min=1)
    else:
        joint_loss = (per_step * joint_mask).sum() / joint_mask.sum().clamp(min=1)
    flag_loss = (flag * flag_mask).sum() / flag_mask.sum().clamp(min=1)
    return joint_loss, flag_loss


def sample_frames(params: MixtureParams, noise: torch.Tensor) -> torch.Tensor:
    """Frames drawn from the mixture and the Bernoulli with given noise, so that the caller owns the
    randomness (the batched and per-example searches then draw exactly the same frames).

    :param params: leading shape [N].
    :param noise: [N, S, J + 2]: uniform for the component, uniform for the flag, then J standard normals
        (`m2l_l2m.decoding.sampling_beam_search.step_noise` draws it).
    :return: frames [N, S, J + 1] (joints, then the 0/1 active flag).
    """
    n, k, j = params.means.shape
    samples = noise.shape[1]
    cdf = params.log_weights.exp().cumsum(-1)  # [N, K]
    component = torch.searchsorted(cdf, noise[..., 0].contiguous()).clamp(max=k - 1)  # [N, S]
    pick = component[..., None].expand(n, samples, j)
    joints = params.means.gather(1, pick) + params.scales.gather(1, pick) * noise[..., 2:]
    flag = (noise[..., 1] < torch.sigmoid(params.active_logit)[:, None]).to(joints.dtype)
    return torch.cat([joints, flag[..., None]], dim=-1)
