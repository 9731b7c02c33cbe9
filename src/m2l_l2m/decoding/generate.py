"""Ranked motions for sentences: sampling beam search over the language-to-motion model, and export."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout, integrate_root
from m2l_l2m.decoding.config import MotionGenerationConfig
from m2l_l2m.decoding.sampling_beam_search import ProposeFn, SampledBeamResult, sampling_beam_search
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.l2m import DecoderState, LanguageToMotion
from m2l_l2m.models.mdn import flag_log_likelihood, sample_frames, samples_log_likelihood, tempered
from m2l_l2m.models.steps import steps_to_frames

FrameSearch = Callable[..., SampledBeamResult]


@torch.no_grad()
def beam_generate(
    model: LanguageToMotion,
    words: torch.Tensor,
    word_lengths: torch.Tensor,
    cfg: MotionGenerationConfig | None = None,
    search: FrameSearch = sampling_beam_search,
) -> SampledBeamResult:
    """W motions (z-scored frames with the flag, 10 Hz) per sentence [B, L], best first; seeded.

    :param cfg: the settings (:class:`~m2l_l2m.decoding.config.MotionGenerationConfig`; None: its
        defaults). With either flag ending the search returns the first W hypotheses to end,
        shorter than ancestral samples; ``length_normalised`` re-ranks them per frame (frame log
        densities are mostly positive, so the total favours long motions).
    :param search: :func:`~m2l_l2m.decoding.sampling_beam_search.sampling_beam_search` or one of
        its signature (the tests' per-example oracle).
    :raises ConfigError: for ``end=duration`` with a model that has no duration head.
    """
    cfg = cfg or MotionGenerationConfig()
    if cfg.end == "duration" and model.duration is None:
        raise ConfigError(
            "model.generation.end=duration needs a model with a duration head (model.net.duration_head=true)"
        )
    r = model.cfg.reduction
    steps = -(-cfg.max_length // r)
    state = model.initial_state(words, word_lengths, max_steps=steps)
    start = model.start_frames(words.shape[0], words.device)
    noise_dims = model.cfg.step_features + 1  # the noise of sample_frames: 2 uniforms and r*J normals
    result = search(frame_proposer(model, cfg), DecoderState.index_select, state, start, cfg.width, cfg.samples, steps,
                    noise_dims, cfg.seed)  # fmt: skip
    if r > 1:
        frames, lengths = steps_to_frames(result.frames, result.lengths, r)
        result = SampledBeamResult(frames=frames, lengths=lengths, scores=result.scores, finished=result.finished)
    return rank_per_frame(result) if cfg.length_normalised else result


def frame_proposer(model: LanguageToMotion, cfg: MotionGenerationConfig) -> ProposeFn:
    """The ``propose`` function of the sampling beam search for ``model`` under ``cfg``: one decoder
    step, S candidates per row drawn from the (tempered) mixture with the given noise, their
    joints' log likelihood (one batched product per step) and their flag's."""
    r, joints = model.cfg.reduction, model.cfg.joints

    def propose(last: torch.Tensor, state: DecoderState, noise: torch.Tensor):  # noqa: ANN202
        params, next_state = model.decoder.step(last, state)
        params = tempered(params, cfg.temperature, cfg.sigma_scale)
        if cfg.shared_noise and r > 1:  # the first frame's normals for all r frames of the step
            normals = noise[..., 2 : 2 + joints].repeat(1, 1, r)
            noise = torch.cat([noise[..., :2], normals], dim=-1)
        if cfg.end == "flag_per_hypothesis":  # the flag's uniform of sample 0 for all S samples of a row
            noise = torch.cat([noise[..., :1], noise[:, :1, 1:2].expand(-1, noise.shape[1], 1), noise[..., 2:]], -1)
        candidates = sample_frames(params, noise)
        if cfg.end == "duration":
            active = (state.elapsed < state.total).to(candidates.dtype)
            candidates[..., -1] = active[:, None]
        joint_ll = samples_log_likelihood(params, candidates[..., :-1])
        return candidates, joint_ll, flag_log_likelihood(params.unsqueeze(1), candidates[..., -1]), next_state

    return propose


def ranked_joints(result: SampledBeamResult) -> list[list[np.ndarray]]:
    """Per input its W generated motions' joints (numpy [T_k, J], z-scored, at least one frame), best first."""
    frames, lengths = result.frames.detach().cpu(), result.lengths.cpu()
    return [[frames[i, k, : max(1, int(lengths[i, k])), :-1].numpy() for k in range(frames.shape[1])]
            for i in range(frames.shape[0])]  # fmt: skip


def rank_per_frame(result: SampledBeamResult) -> SampledBeamResult:
    """The W results of each input re-sorted by score per frame (stable: ties keep their order)."""
    per_frame = result.scores / result.lengths.clamp(min=1)
    order = torch.sort(per_frame, dim=1, descending=True, stable=True).indices
    pick = order[:, :, None, None].expand_as(result.frames)
    return SampledBeamResult(
        frames=result.frames.gather(1, pick),
        lengths=result.lengths.gather(1, order),
        scores=result.scores.gather(1, order),
        finished=result.finished.gather(1, order),
    )


def to_radians(frames: torch.Tensor, length: int, norm: NormStats) -> np.ndarray:
    """The active part of one generated motion [T, F+1] (z-scores + flag) in physical units
    [length, F]: joint angles in radians, then any root columns in m/s and rad/s."""
    return np.asarray(norm.denormalize(frames[:length, :-1].detach().cpu().numpy()), dtype=np.float32)


def to_mmm(
    features_10hz: np.ndarray,
    layout: MotionLayout | Sequence[str],
    source_rate: float = 10.0,
    rate: float = 100.0,
) -> MMMMotion:
    """An MMM motion at ``rate`` Hz, linearly interpolated from [T, F] features at ``source_rate`` Hz.

    :param layout: the model's columns, or bare joint names (F = J). With a root block the root
        trajectory is its integral (:func:`~m2l_l2m.data.root.integrate_root`), starting at the
        origin facing +y; without one the root stays at the origin (zeros: "no trajectory").
    """
    if not isinstance(layout, MotionLayout):
        layout = MotionLayout(tuple(layout))
    steps = features_10hz.shape[0]
    if steps == 0:
        raise ValueError("cannot export an empty motion")
    if features_10hz.shape[1] != layout.width:
        raise ValueError(f"expected {layout.width} feature columns ({len(layout.joints)} joints"
                         f"{' + root' if layout.has_root else ''}), got {features_10hz.shape[1]}")  # fmt: skip
    t_src = np.arange(steps) / source_rate
    t_out = np.round(np.arange(int(round((steps - 1) * rate / source_rate)) + 1) / rate, 6)

    def resample(columns: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(t_out, t_src, columns[:, j]) for j in range(columns.shape[1])], 1)

    n = len(t_out)
    root = layout.root_part(features_10hz)
    if root is None:
        position, rotation = np.zeros((n, 3)), np.zeros((n, 3))
    else:
        position, rotation = (resample(x) for x in integrate_root(root, source_rate))
    return MMMMotion(
        joint_names=list(layout.joints),
        joint_angles=resample(layout.joint_part(features_10hz)).astype(np.float32),
        timesteps=t_out,
        root_position=position,
        root_rotation=rotation,
        name="generated",
    )
