"""The motion tokenizer's codebook: vectors learnt by exponential moving averages of the encoder
outputs assigned to each code (van den Oord et al. 2017, appendix), a code that no output has chosen
for a while reset to a random encoder output of the batch (Dhariwal et al. 2020, Jukebox), and the
perplexity of the codes used."""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn
from torch.nn import functional as F

from m2l_l2m.models.masks import step_mask


class Quantized(NamedTuple):
    """What the codebook makes of encoder outputs.

    :ivar vectors: [B, N, D] the chosen codes' vectors, with the straight-through gradient.
    :ivar codes: [B, N] int64 code indices (0 at padding).
    :ivar commitment: the commitment loss, mean over real steps.
    """

    vectors: torch.Tensor
    codes: torch.Tensor
    commitment: torch.Tensor


class EMACodebook(nn.Module):
    """A codebook [K, D] learnt by exponential moving averages, with dead-code reset.

    Buffers, not parameters: ``embedding`` [K, D], ``cluster_size`` [K] and ``embedding_sum`` [K, D]
    (the EMAs of each code's count and sum of assigned outputs), ``unused`` [K] (training steps since
    each code was last chosen).
    """

    def __init__(self, codes: int, size: int, decay: float = 0.99, dead_after: int = 20, eps: float = 1e-5) -> None:
        super().__init__()
        self.decay, self.dead_after, self.eps = decay, dead_after, eps
        embedding = torch.randn(codes, size) * 0.1
        self.register_buffer("embedding", embedding)
        self.register_buffer("cluster_size", torch.ones(codes))
        self.register_buffer("embedding_sum", embedding.clone())
        self.register_buffer("unused", torch.zeros(codes, dtype=torch.long))
        self.register_buffer("initialised", torch.tensor(False))

    @property
    def codes(self) -> int:
        return self.embedding.shape[0]

    def nearest(self, flat: torch.Tensor) -> torch.Tensor:
        """[M, D] vectors -> [M] indices of their nearest codes (squared Euclidean distance)."""
        distance = flat.pow(2).sum(1, keepdim=True) - 2 * flat @ self.embedding.t() + self.embedding.pow(2).sum(1)
        return distance.argmin(dim=1)

    def forward(self, outputs: torch.Tensor, lengths: torch.Tensor) -> Quantized:
        """Quantise encoder outputs [B, N, D] with [B] real steps; in training, update the codebook."""
        b, n, d = outputs.shape
        real = step_mask(lengths, n)[:, 0, :].bool()  # [B, N]
        flat = outputs[real]  # [M, D]
        if self.training:
            self.update(flat.detach())
        codes = torch.zeros(b, n, dtype=torch.long, device=outputs.device)
        codes[real] = self.nearest(flat.detach())
        chosen = self.embedding[codes] * real[..., None]
        commitment = F.mse_loss(outputs[real], chosen[real].detach()) if flat.numel() else outputs.sum() * 0
        vectors = outputs + (chosen - outputs).detach()  # straight-through
        return Quantized(vectors * real[..., None], codes, commitment)

    @torch.no_grad()
    def update(self, flat: torch.Tensor) -> None:
        """One EMA step from encoder outputs [M, D], then reset codes unused for ``dead_after`` steps
        to random rows of ``flat``."""
        if flat.shape[0] == 0:
            return
        if not bool(self.initialised):  # start from the data: K random outputs of the first batch
            self.embedding.copy_(_random_rows(flat, self.codes))
            self.embedding_sum.copy_(self.embedding)
            self.cluster_size.fill_(1.0)
            self.initialised.fill_(True)
        index = self.nearest(flat)
        onehot = F.one_hot(index, self.codes).to(flat.dtype)  # [M, K]
        counts = onehot.sum(0)
        self.cluster_size.mul_(self.decay).add_(counts, alpha=1 - self.decay)
        self.embedding_sum.mul_(self.decay).add_(onehot.t() @ flat, alpha=1 - self.decay)
        total = self.cluster_size.sum()
        smoothed = (self.cluster_size + self.eps) / (total + self.codes * self.eps) * total  # Laplace smoothing
        self.embedding.copy_(self.embedding_sum / smoothed[:, None])
        self.unused.add_(1).masked_fill_(counts > 0, 0)
        dead = self.unused >= self.dead_after
        if bool(dead.any()):
            fresh = _random_rows(flat, int(dead.sum()))
            self.embedding[dead] = fresh
            self.embedding_sum[dead] = fresh
            self.cluster_size[dead] = 1.0
            self.unused[dead] = 0


def _random_rows(flat: torch.Tensor, count: int) -> torch.Tensor:
    """``count`` rows of [M, D] drawn at random (with replacement when M < count), plus a little noise."""
    index = torch.randint(flat.shape[0], (count,), device=flat.device)
    return flat[index] + 1e-3 * torch.randn(count, flat.shape[1], device=flat.device, dtype=flat.dtype)


def perplexity(codes: torch.Tensor, lengths: torch.Tensor, size: int) -> tuple[float, int]:
    """(perplexity of the code distribution, codes used) over the real steps of [B, N] codes."""
    real = step_mask(lengths, codes.shape[1])[:, 0, :].bool()
    counts = torch.bincount(codes[real], minlength=size).double()
    if counts.sum() == 0:
        return 0.0, 0
    p = counts / counts.sum()
    entropy = -(p[p > 0] * p[p > 0].log()).sum()
    return float(entropy.exp()), int((counts > 0).sum())
