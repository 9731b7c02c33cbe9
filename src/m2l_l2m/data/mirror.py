"""Mirror images across the body's sagittal plane, for mirror augmentation (``data.mirror_augment``).

The MMM model's two sides mirror each other: with its L and R joints swapped and its rotations
about y and z negated (x kept; the midfoot's ``Mrot`` negated), a motion's forward kinematics is
the mirror image of the original (``tests/analysis/test_skeleton.py``, on the real 00001 walk). The
root block mirrors with its leftward velocity and yaw rate negated. A sentence mirrors with "left"
and "right" swapped (:data:`MIRROR_WORDS`; forward and backward are not a mirror image).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import ROOT_FEATURES

MIRROR_WORDS = {"left": "right", "right": "left"}
"""The words a mirror image swaps."""
_ROOT_SIGNS = dict(zip(ROOT_FEATURES, (1.0, -1.0, 1.0, -1.0)))


def mirror_tokens(tokens: Sequence[str]) -> list[str]:
    """``tokens`` with "left" and "right" swapped."""
    return [MIRROR_WORDS.get(t, t) for t in tokens]


def mirror_columns(columns: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """How each column of a mirrored motion comes from the original: ``mirrored[:, j] = sign[j] *
    original[:, source[j]]``.

    :param columns: joint names (``"LSy_joint"`` or ``"LSy"``), then any of :data:`ROOT_FEATURES`.
    :return: ``source`` [F] int64 and ``sign`` [F] float32.
    """
    short = [c.removesuffix("_joint") for c in columns]
    index = {name: i for i, name in enumerate(short)}
    source, sign = np.zeros(len(short), dtype=np.int64), np.ones(len(short), dtype=np.float32)
    for j, name in enumerate(short):
        if name in _ROOT_SIGNS:
            source[j], sign[j] = j, _ROOT_SIGNS[name]
            continue
        partner = ({"L": "R", "R": "L"}[name[0]] + name[1:]) if name[0] in "LR" else name
        if partner not in index:
            raise ValueError(f"cannot mirror column {columns[j]!r}: its other side {partner!r} is not a column")
        source[j] = index[partner]
        sign[j] = -1.0 if name.endswith(("y", "z", "Mrot")) else 1.0
    return source, sign


@dataclass(frozen=True)
class NormalisedMirror:
    """The mirror image of z-scored motions, in z-scores: ``z'[:, j] = scale[j] * z[:, source[j]] +
    shift[j]`` (mirror the angles, then z-score them with the same statistics)."""

    source: torch.Tensor
    scale: torch.Tensor
    shift: torch.Tensor

    @classmethod
    def of(cls, columns: Sequence[str], norm: NormStats) -> NormalisedMirror:
        source, sign = mirror_columns(columns)
        mean, std = norm.mean.astype(np.float64), norm.std.astype(np.float64)
        if len(mean) != len(source):
            raise ValueError(f"{len(source)} columns for statistics of {len(mean)}")
        scale = sign * std[source] / std
        shift = (sign * mean[source] - mean) / std
        return cls(torch.as_tensor(source), torch.as_tensor(scale, dtype=torch.float32),
                   torch.as_tensor(shift, dtype=torch.float32))  # fmt: skip

    def __call__(self, motion: torch.Tensor) -> torch.Tensor:
        """[T, F] z-scored frames -> the [T, F] z-scored frames of their mirror image."""
        return motion[:, self.source] * self.scale + self.shift
