"""Each frame's neighbourhood in numbers, for the describer's step head (``step_head_input=windows``):
per feature the mean, standard deviation, mean absolute change and range over the ``window``
frames centred on the frame, the edges of each motion repeated. Gaits that differ in pace (a jog
and a run) and kinds that differ in one limb's reach (a stomp and a kick) differ in these more
plainly than in any one frame. The describer's own code: the step reader that scores descriptions
(``metrics/step_reader.py``) computes its features apart.
"""

from __future__ import annotations

import torch

WINDOW = 11
"""Frames (10 Hz) of the window: 1.1 s, about one stride of a walk."""
STATISTICS = 4
"""Numbers per feature: mean, standard deviation, mean absolute change, range."""


def window_statistics(motion: torch.Tensor, lengths: torch.Tensor, window: int = WINDOW) -> torch.Tensor:
    """[B, T, F] frames with [B] ``lengths`` -> [B, T, 4F]: per frame and feature the mean, std,
    mean |change between successive frames| and max - min over the ``window`` frames centred on it,
    frames before a motion's start or after its end replaced by its first or last (padding is never
    read by a real frame; the rows of padding frames are computed but mean nothing).

    >>> x = torch.tensor([[[0.0], [1.0], [3.0]]])
    >>> [round(v, 4) for v in window_statistics(x, torch.tensor([3]), window=3)[0, 1].tolist()]  # frames 0, 1, 3
    [1.3333, 1.2472, 1.5, 3.0]
    """
    if window < 1 or window % 2 == 0:
        raise ValueError(f"the window must be an odd number of frames, got {window}")
    batch, frames, _ = motion.shape
    half = window // 2
    offsets = torch.arange(-half, half + 1, device=motion.device)
    index = torch.arange(frames, device=motion.device)[:, None] + offsets[None, :]  # [T, W]
    last = (lengths.to(motion.device) - 1).clamp(min=0)[:, None, None]  # [B, 1, 1]
    index = torch.minimum(index.clamp(min=0)[None], last)  # [B, T, W], the edges repeated
    views = motion[torch.arange(batch, device=motion.device)[:, None, None], index]  # [B, T, W, F]
    change = (views[:, :, 1:] - views[:, :, :-1]).abs().mean(2) if window > 1 else torch.zeros_like(motion)
    spread = views.amax(2) - views.amin(2)
    return torch.cat([views.mean(2), views.std(2, unbiased=False), change, spread], dim=-1)
