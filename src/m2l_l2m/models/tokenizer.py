"""A motion tokenizer: a 1-D convolutional VQ-VAE over down-sampled frames (after T2M-GPT, Zhang et
al. 2023), plain ``torch.nn``.

A motion [B, T, F] (z-scored joint angles and, with ``data.root_features``, the root block; no
active flag) becomes ``ceil(T / 2**levels)`` codes, each an index into a codebook of ``codes``
vectors; the decoder turns codes back into frames. The codebook is learnt by exponential moving
averages of the encoder outputs assigned to each code (van den Oord et al. 2017, appendix), and a
code that no output has chosen for a while is reset to a random encoder output of the batch
(Dhariwal et al. 2020, Jukebox), so that the whole vocabulary stays in use.

Padding never changes a code (models/conv_stacks.py). The codebook is models/quantizer.py, the
losses models/tokenizer_losses.py.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

import torch
from torch import nn

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.conv_stacks import MotionDecoder1D, MotionEncoder1D
from m2l_l2m.models.masks import code_lengths, step_mask
from m2l_l2m.models.quantizer import EMACodebook, Quantized
from m2l_l2m.models.retired import RETIRED_IN, drop_retired

RETIRED_OPTIONS = {"root_gate_input": "decoder"}
"""``model.net`` options measured without a gain (docs/models.md, "Retired options"), with the value at
which each did nothing: what older checkpoints hold."""


@dataclass(frozen=True)
class TokenizerConfig:
    """Sizes of the tokenizer (``model.net``); the defaults are sized for a 2-core CPU.

    T2M-GPT uses 512 codes of 512 dimensions, width 512, down-sampling x4 at 20 Hz (a code for
    0.2 s). Here frames are at 10 Hz, so one level of down-sampling (x2) keeps a code at 0.2 s.
    """

    motion_features: int  # F: the joints and any root columns (no active flag)
    codes: int = 256
    code_size: int = 64
    width: int = 128
    levels: int = 1  # down-sampling x 2**levels in time
    depth: int = 2  # residual blocks per level (dilations 1, 3, 9, ...)
    decay: float = 0.99  # EMA of the codebook
    commitment: float = 0.02
    dead_after: int = 20  # training steps without a use before a code is reset
    posture: bool = True  # each motion's mean frame travels beside its codes (see MotionTokenizer)
    root_columns: int = 0  # the last this many features are the root block (set from the data layout)
    root_gate: bool = False  # the decoder also says whether the root moves at all (see MotionTokenizer)
    spread: bool = False  # each motion's spread per feature travels beside its codes too (see MotionTokenizer)

    def __post_init__(self) -> None:
        for name in ("motion_features", "codes", "code_size", "width", "levels", "depth", "dead_after"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"model.net.{name} must be a positive integer, got {value!r}")
        columns = self.root_columns
        if isinstance(columns, bool) or not isinstance(columns, int) or not 0 <= columns <= self.motion_features:
            raise ConfigError(f"model.net.root_columns must be in [0, {self.motion_features}], got {columns!r}")
        if self.root_gate and not (self.root_columns and self.posture):
            raise ConfigError("model.net.root_gate needs the root block (data.root_features=true) and "
                              "model.net.posture=true: it gates the root's motion about its mean")  # fmt: skip
        if self.spread and not self.posture:
            raise ConfigError("model.net.spread needs model.net.posture=true: the spread is about the mean frame")
        if not 0.0 < self.decay < 1.0:
            raise ConfigError(f"model.net.decay must be in (0, 1), got {self.decay}")
        if self.commitment < 0:
            raise ConfigError(f"model.net.commitment must be >= 0, got {self.commitment}")

    @property
    def stride(self) -> int:
        """Frames per code."""
        return 2**self.levels

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_options(cls, **net: object) -> TokenizerConfig:
        """From ``model.net`` (or a checkpoint's): retired options dropped where they hold their
        neutral value, refused otherwise."""
        return cls(**drop_retired(net, RETIRED_OPTIONS, "model.net.", RETIRED_IN))


class Reconstruction(NamedTuple):
    """What :meth:`MotionTokenizer.forward` makes of a batch.

    :ivar frames: [B, T, F] the rebuilt frames (in training the root ungated).
    :ivar quantized: the codebook's :class:`Quantized`.
    :ivar root_moving: [B] logits of each motion's root moving, or None without ``root_gate``.
    """

    frames: torch.Tensor
    quantized: Quantized
    root_moving: torch.Tensor | None = None


class Tokens(NamedTuple):
    """A motion as the tokenizer writes it.

    :ivar codes: [B, N] int64 code indices (0 after each row's end).
    :ivar counts: [B] codes per row.
    :ivar posture: [B, F] each motion's mean frame (z units), or None without ``posture``.
    :ivar spread: [B, F] each motion's spread about it (:func:`frame_spread`), or None without ``spread``.
    """

    codes: torch.Tensor
    counts: torch.Tensor
    posture: torch.Tensor | None = None
    spread: torch.Tensor | None = None


Statistics = tuple[torch.Tensor | None, torch.Tensor | None]
"""A motion's (posture, spread) beside its codes, [B, F] each or None."""

SPREAD_FLOOR = 0.1
"""z units: the least spread a feature is divided by, so that a feature that barely moves (the
subject's noise on a joint the action leaves alone, a still root) is not blown up for the codes."""


def mean_frame(frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """[B, T, F] frames with [B] lengths -> [B, F], the mean over each row's real frames."""
    mask = step_mask(lengths, frames.shape[1]).transpose(1, 2)
    return (frames * mask).sum(1) / lengths.clamp(min=1)[:, None].to(frames.dtype)


def frame_spread(frames: torch.Tensor, lengths: torch.Tensor, posture: torch.Tensor) -> torch.Tensor:
    """[B, T, F] frames with [B] lengths about their [B, F] mean frames -> [B, F], each feature's
    spread over the row's real frames: ``sqrt(variance + SPREAD_FLOOR**2)``."""
    return (mean_frame((frames - posture[:, None]) ** 2, lengths) + SPREAD_FLOOR**2).sqrt()


class MotionTokenizer(nn.Module):
    """Encoder, EMA codebook and decoder.

    With ``posture`` (the default) a motion is its mean frame, F numbers, and the codes of what it
    does around that mean: the encoder reads the frames less their mean and the decoder's output is
    added to it. On the synthetic corpus 63 % of the variance of the z-scored features lies between
    motions (each motion's own stance, and its mean speed and turn rate), which a code of 8 bits per
    0.2 s cannot carry; the mean frame carries it exactly (docs/tokens.md).

    With ``root_gate`` the decoder also writes a logit of the root's moving at all (the mean of a
    per-frame channel over the motion's frames); where it is negative the root block is its mean, a
    still root exactly still. The synthetic recordings of kinds done on the spot hold the root
    exactly still, which a reconstruction's jitter of a few hundredths of z unsettles
    (docs/experiments.md); the gate is trained by
    :func:`~m2l_l2m.models.tokenizer_losses.root_gate_loss`.

    With ``spread`` each motion's spread per feature (:func:`frame_spread`) travels beside the
    posture: the encoder reads the frames about their mean divided by it, and the decoder's output is
    multiplied by it, so that a motion's amplitude (a jog's, between a walk's and a run's) is carried
    as a number rather than by the nearest code (docs/steps.md, "What the codes lose of a gait").
    """

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = MotionEncoder1D(cfg)
        self.codebook = EMACodebook(cfg.codes, cfg.code_size, cfg.decay, cfg.dead_after)
        self.decoder = MotionDecoder1D(cfg)

    def _centred(self, frames: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, Statistics]:
        """Frames [B, T, F] -> (what the encoder reads [B, T, F], (posture, spread) [B, F] each, None
        for each the tokenizer has not)."""
        if not self.cfg.posture:
            return frames, (None, None)
        posture = mean_frame(frames, lengths)
        spread = frame_spread(frames, lengths, posture) if self.cfg.spread else None
        centred = (frames - posture[:, None]) * step_mask(lengths, frames.shape[1]).transpose(1, 2)
        return (centred if spread is None else centred / spread[:, None]), (posture, spread)

    def _restored(self, frames: torch.Tensor, about: Statistics, lengths: torch.Tensor) -> torch.Tensor:
        """Decoded frames [B, T, F] about the posture -> frames: times the spread, plus the posture,
        zero after each row's [B] ``lengths``.

        :raises ValueError: when a tokenizer with ``posture`` (``spread``) gets none.
        """
        posture, spread = about
        if self.cfg.posture:
            if posture is None:
                raise ValueError("this tokenizer's motions need a posture (each motion's mean frame) beside the codes")
            if self.cfg.spread:
                if spread is None:
                    raise ValueError("this tokenizer's motions need a spread (model.net.spread) beside the codes")
                frames = frames * spread[:, None]
            frames = frames + posture[:, None]
        return frames * step_mask(lengths, frames.shape[1]).transpose(1, 2)

    @property
    def statistics_width(self) -> int:
        """How many numbers travel beside a motion's codes: F for the posture, 2F with the spread, 0."""
        return self.cfg.motion_features * (int(self.cfg.posture) + int(self.cfg.spread))

    def statistics(self, tokens: Tokens) -> torch.Tensor | None:
        """[B, statistics_width]: the posture, then the log spread (what a language model predicts
        beside the codes), or None without a posture."""
        if not self.cfg.posture:
            return None
        return tokens.posture if not self.cfg.spread else torch.cat([tokens.posture, tokens.spread.log()], dim=-1)

    def amplified(self, statistics: torch.Tensor | None, log_factor: torch.Tensor) -> torch.Tensor | None:
        """[B, statistics_width] :meth:`statistics` with each motion's whole spread multiplied by
        exp(``log_factor`` [B]); unchanged without the spread."""
        if statistics is None or not self.cfg.spread:
            return statistics
        posture, log_spread = statistics.split(self.cfg.motion_features, dim=-1)
        return torch.cat([posture, log_spread + log_factor.to(log_spread)[:, None]], dim=-1)

    def tokens_with(self, codes: torch.Tensor, counts: torch.Tensor, statistics: torch.Tensor | None) -> Tokens:
        """Tokens of [B, N] codes and [B] counts with [B, statistics_width] :meth:`statistics`."""
        if statistics is None or not self.cfg.spread:
            return Tokens(codes, counts, statistics)
        posture, log_spread = statistics.split(self.cfg.motion_features, dim=-1)
        return Tokens(codes, counts, posture, log_spread.exp())

    def _gated(
        self, decoded: torch.Tensor, lengths: torch.Tensor, gate: bool
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Decoder output [B, T, F(+1)] of motions of [B] frames -> ([B, T, F] frames about the
        posture, [B] root-moving logits or None); ``gate``: the root of a still motion set to 0."""
        if not self.cfg.root_gate:
            return decoded, None
        mask = step_mask(lengths, decoded.shape[1])[:, 0, :]  # [B, T]
        logits = (decoded[..., -1] * mask).sum(1) / mask.sum(1).clamp(min=1)
        frames = decoded[..., :-1]
        if gate:
            split = frames.shape[-1] - self.cfg.root_columns
            moving = (logits > 0).to(frames.dtype)[:, None, None]
            frames = torch.cat([frames[..., :split], frames[..., split:] * moving], dim=-1)
        return frames, logits

    def forward(self, frames: torch.Tensor, lengths: torch.Tensor) -> Reconstruction:
        """Reconstruct frames [B, T, F] with [B] lengths (out of training with the root gated)."""
        n = code_lengths(lengths, self.cfg.stride)
        centred, about = self._centred(frames, lengths)
        quantized = self.codebook(self.encoder(centred, lengths), n)
        decoded = self.decoder(quantized.vectors, n)[:, : frames.shape[1]]
        rebuilt, root_moving = self._gated(decoded, lengths, gate=not self.training)
        return Reconstruction(self._restored(rebuilt, about, lengths), quantized, root_moving)

    @torch.no_grad()
    def encode(self, frames: torch.Tensor, lengths: torch.Tensor) -> Tokens:
        """The tokens of frames [B, T, F] with [B] lengths."""
        n = code_lengths(lengths, self.cfg.stride)
        centred, about = self._centred(frames, lengths)
        outputs = self.encoder(centred, lengths)
        real = step_mask(n, outputs.shape[1])[:, 0, :].bool()
        codes = torch.zeros(outputs.shape[:2], dtype=torch.long, device=frames.device)
        codes[real] = self.codebook.nearest(outputs[real])
        return Tokens(codes, n, *about)

    @torch.no_grad()
    def decode(self, tokens: Tokens) -> torch.Tensor:
        """Frames [B, N * stride, F] of tokens (zeros after each row's ``counts * stride`` frames).

        :raises ValueError: when a tokenizer with ``posture`` (``spread``) gets tokens without one.
        """
        codes, counts = tokens.codes, tokens.counts
        vectors = self.codebook.embedding[codes] * step_mask(counts, codes.shape[1]).transpose(1, 2)
        frames, _ = self._gated(self.decoder(vectors, counts), counts * self.cfg.stride, gate=True)
        if not self.cfg.posture:
            return frames
        return self._restored(frames, (tokens.posture, tokens.spread), counts * self.cfg.stride)


STILL_ROOT = 1e-4
"""The largest |root feature - its mean| (z units) of a motion whose root :func:`root_moves` says
is still: a still root's features are constant, so about it they are zero to float precision."""


def root_moves(frames: torch.Tensor, lengths: torch.Tensor, root_columns: int) -> torch.Tensor:
    """[B, T, F] frames with [B] lengths -> [B] bool: does the last ``root_columns`` features'
    block leave its mean by more than :data:`STILL_ROOT` at any real frame."""
    mask = step_mask(lengths, frames.shape[1]).transpose(1, 2)  # [B, T, 1]
    root = frames[..., frames.shape[-1] - root_columns :]
    about = (root - mean_frame(root, lengths)[:, None]).abs() * mask
    return about.flatten(1).amax(1) > STILL_ROOT


def with_active_flag(frames: torch.Tensor, frame_lengths: torch.Tensor) -> torch.Tensor:
    """Frames [N, T, F] with [N] active lengths -> [N, T, F+1]: the active flag appended (1, then 0)."""
    active = torch.arange(frames.shape[1], device=frames.device)[None, :] < frame_lengths[:, None]
    return torch.cat([frames, active[..., None].to(frames.dtype)], dim=-1)
