"""Motion preprocessing (paper section 3.1): z-scores, down-sampling with offsets, active flag, padding."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from m2l_l2m.errors import ConfigError, UsageError


@dataclass
class NormStats:
    """Per-joint mean and standard deviation, from the training split only.

    :ivar mean: [J] float32.
    :ivar std: [J] float32, floored at ``eps`` so that a joint that never moves stays finite.
    """

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, motions: Iterable[np.ndarray], eps: float = 1e-4) -> NormStats:
        """From [T_i, J] arrays: statistics over every frame of every motion (float64 sums)."""
        count, total, total_sq = 0, None, None
        for m in motions:
            m64 = m.astype(np.float64)
            total = m64.sum(0) if total is None else total + m64.sum(0)
            total_sq = (m64**2).sum(0) if total_sq is None else total_sq + (m64**2).sum(0)
            count += m.shape[0]
        if count == 0 or total is None or total_sq is None:
            raise UsageError("cannot fit normalisation statistics on no frames")
        mean = total / count
        var = np.maximum(total_sq / count - mean**2, 0.0)
        return cls(mean=mean.astype(np.float32), std=np.maximum(np.sqrt(var), eps).astype(np.float32))

    def normalize(self, joints: np.ndarray) -> np.ndarray:
        """[..., J] radians -> z-scores."""
        return ((joints - self.mean) / self.std).astype(np.float32)

    def denormalize(self, z: np.ndarray | torch.Tensor) -> np.ndarray | torch.Tensor:
        """[..., J] z-scores -> radians (tensor in, tensor out)."""
        if isinstance(z, torch.Tensor):
            return z * torch.as_tensor(self.std, device=z.device) + torch.as_tensor(self.mean, device=z.device)
        return (z * self.std + self.mean).astype(np.float32)

    def to_dict(self) -> dict[str, list[float]]:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict[str, Sequence[float]]) -> NormStats:
        return cls(mean=np.asarray(d["mean"], np.float32), std=np.asarray(d["std"], np.float32))


def downsample(joints: np.ndarray, factor: int, offset: int) -> np.ndarray:
    """Frames ``offset, offset + factor, ...`` of a [T, J] motion: [ceil((T - offset) / factor), J].

    With offsets 0..factor-1 the pieces cover every frame exactly once.
    """
    if not 0 <= offset < factor:
        raise ValueError(f"offset must be in [0, {factor}), got {offset}")
    return joints[offset::factor]


def downsampled_length(num_frames: int, factor: int, offset: int) -> int:
    """Length of :func:`downsample`'s result without computing it."""
    return max(0, -(-(num_frames - offset) // factor))


def pad_motions(motions: Sequence[torch.Tensor], pad_to: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Stack [T_i, J] motions into [B, T, J+1]: the active flag appended, zeros after each end.

    :param pad_to: T; the longest motion by default. Shorter than the longest is an error.
    :return: (motion [B, T, J+1] float32 with the flag in the last column, lengths [B] int64).
    """
    lengths = torch.tensor([m.shape[0] for m in motions], dtype=torch.long)
    longest = int(lengths.max()) if len(motions) else 0
    steps = longest if pad_to is None else pad_to
    if steps < longest:
        raise ConfigError(f"pad_to={pad_to} is shorter than the longest motion ({longest} steps)")
    n_joints = motions[0].shape[1] if motions else 0
    out = torch.zeros(len(motions), steps, n_joints + 1, dtype=torch.float32)
    for i, m in enumerate(motions):
        out[i, : m.shape[0], :n_joints] = m
        out[i, : m.shape[0], n_joints] = 1.0
    return out, lengths


def pad_words(sequences: Sequence[Sequence[int]], pad_id: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """[B, L] int64 word ids padded with ``pad_id``, and the lengths [B]."""
    lengths = torch.tensor([len(s) for s in sequences], dtype=torch.long)
    out = torch.full((len(sequences), int(lengths.max()) if len(sequences) else 0), pad_id, dtype=torch.long)
    for i, s in enumerate(sequences):
        out[i, : len(s)] = torch.as_tensor(list(s), dtype=torch.long)
    return out, lengths
