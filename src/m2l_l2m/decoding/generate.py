"""Ranked motions for sentences: sampling beam search over the language-to-motion model, and export."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.data.motion import NormStats
from m2l_l2m.decoding.beam import SampledBeamResult, sampling_beam_search, sampling_beam_search_reference
from m2l_l2m.models.l2m import DecoderState, LanguageToMotion
from m2l_l2m.models.mdn import flag_log_likelihood, joint_log_likelihood, sample_frames


@torch.no_grad()
def beam_generate(
    model: LanguageToMotion,
    words: torch.Tensor,
    word_lengths: torch.Tensor,
    width: int = 5,
    samples: int = 10,
    max_length: int = 300,
    seed: int = 0,
    reference: bool = False,
) -> SampledBeamResult:
    """W motions (z-scored frames with the flag, 10 Hz) per sentence [B, L], best first; seeded."""

    def propose(last: torch.Tensor, state: DecoderState, noise: torch.Tensor):  # noqa: ANN202
        params, state = model.decoder.step(last, state)
        candidates = sample_frames(params, noise)
        per_sample = params.unsqueeze(1)
        joint_ll = joint_log_likelihood(per_sample, candidates[..., :-1])
        return candidates, joint_ll, flag_log_likelihood(per_sample, candidates[..., -1]), state

    search = sampling_beam_search_reference if reference else sampling_beam_search
    state = model.initial_state(words, word_lengths)
    start = model.start_frames(words.shape[0], words.device)
    noise_dims = model.cfg.motion_features + 1
    return search(propose, DecoderState.index_select, state, start, width, samples, max_length, noise_dims, seed)


def to_radians(frames: torch.Tensor, length: int, norm: NormStats) -> np.ndarray:
    """The active part of one generated motion [T, F] (z-scores + flag) as joint angles [length, J]."""
    return np.asarray(norm.denormalize(frames[:length, :-1].detach().cpu().numpy()), dtype=np.float32)


def to_mmm(
    joints_10hz: np.ndarray, joint_names: Sequence[str], source_rate: float = 10.0, rate: float = 100.0
) -> MMMMotion:
    """An MMM motion at ``rate`` Hz, linearly interpolated from [T, J] angles at ``source_rate`` Hz.

    The root stays at the origin (the model generates joint angles only).
    """
    steps = joints_10hz.shape[0]
    if steps == 0:
        raise ValueError("cannot export an empty motion")
    t_src = np.arange(steps) / source_rate
    t_out = np.round(np.arange(int(round((steps - 1) * rate / source_rate)) + 1) / rate, 6)
    angles = np.stack([np.interp(t_out, t_src, joints_10hz[:, j]) for j in range(joints_10hz.shape[1])], 1)
    n = len(t_out)
    return MMMMotion(
        joint_names=list(joint_names),
        joint_angles=angles.astype(np.float32),
        timesteps=t_out,
        root_position=np.zeros((n, 3)),
        root_rotation=np.zeros((n, 3)),
        name="generated",
    )
