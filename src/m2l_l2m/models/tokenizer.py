"""A motion tokenizer: a 1-D convolutional VQ-VAE over down-sampled frames (after T2M-GPT, Zhang et
al. 2023), plain ``torch.nn``.

A motion [B, T, F] (z-scored joint angles and, with ``data.root_features``, the root block; no
active flag) becomes ``ceil(T / 2**levels)`` codes, each an index into a codebook of ``codes``
vectors; the decoder turns codes back into frames. The codebook is learnt by exponential moving
averages of the encoder outputs assigned to each code (van den Oord et al. 2017, appendix), and a
code that no output has chosen for a while is reset to a random encoder output of the batch
(Dhariwal et al. 2020, Jukebox), so that the whole vocabulary stays in use.

Padding never changes a code: every layer's output is multiplied by the mask of real steps at its
own resolution, which is exactly what the convolutions' zero padding sees at a sequence's end, so a
motion gets the same codes alone and in a padded batch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

import torch
from torch import nn
from torch.nn import functional as F

from m2l_l2m.errors import ConfigError

ROOT_GATE_INPUTS = ("decoder", "codes")
"""What the root gate reads: the decoder (one more output channel, trained with it) or the codes
(a head of its own on the code vectors, detached: the reconstruction is the ungated tokenizer's)."""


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
    root_gate_input: str = "decoder"  # the gate as one more decoder channel, or a head of its own on the codes

    def __post_init__(self) -> None:
        for name in ("motion_features", "codes", "code_size", "width", "levels", "depth", "dead_after"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"model.net.{name} must be a positive integer, got {value!r}")
        columns = self.root_columns
        if isinstance(columns, bool) or not isinstance(columns, int) or not 0 <= columns <= self.motion_features:
            raise ConfigError(f"model.net.root_columns must be in [0, {self.motion_features}], got {columns!r}")
        if self.root_gate_input not in ROOT_GATE_INPUTS:
            raise ConfigError(f"model.net.root_gate_input must be one of {', '.join(ROOT_GATE_INPUTS)}, "
                              f"got {self.root_gate_input!r}")  # fmt: skip
        if self.root_gate and not (self.root_columns and self.posture):
            raise ConfigError("model.net.root_gate needs the root block (data.root_features=true) and "
                              "model.net.posture=true: it gates the root's motion about its mean")  # fmt: skip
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


def code_lengths(frame_lengths: torch.Tensor, stride: int) -> torch.Tensor:
    """[B] frames -> [B] codes: ``ceil(frames / stride)``."""
    return torch.div(frame_lengths + stride - 1, stride, rounding_mode="floor")


def step_mask(lengths: torch.Tensor, steps: int) -> torch.Tensor:
    """[B] lengths -> [B, 1, steps] float mask, 1 at real steps."""
    return (torch.arange(steps, device=lengths.device)[None, :] < lengths[:, None]).float()[:, None, :]


class ResidualBlock(nn.Module):
    """x + conv1x1(relu(conv3(relu(x)))) with a dilated 3-wide convolution; masked after."""

    def __init__(self, width: int, dilation: int) -> None:
        super().__init__()
        self.conv = nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation)
        self.project = nn.Conv1d(width, width, 1)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """[B, C, T] with mask [B, 1, T] -> [B, C, T]."""
        h = self.conv(F.relu(x)) * mask
        return (x + self.project(F.relu(h))) * mask


class MotionEncoder1D(nn.Module):
    """Frames [B, T, F] -> encoder outputs [B, N, D], N = ceil(T / stride)."""

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.inp = nn.Conv1d(cfg.motion_features, cfg.width, 3, padding=1)
        self.down = nn.ModuleList(nn.Conv1d(cfg.width, cfg.width, 4, stride=2, padding=1) for _ in range(cfg.levels))
        self.blocks = nn.ModuleList(
            nn.ModuleList(ResidualBlock(cfg.width, 3**d) for d in range(cfg.depth)) for _ in range(cfg.levels)
        )
        self.out = nn.Conv1d(cfg.width, cfg.code_size, 3, padding=1)

    def forward(self, frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        x = frames.transpose(1, 2)
        mask = step_mask(lengths, x.shape[-1])
        x = F.relu(self.inp(x * mask)) * mask
        for down, blocks in zip(self.down, self.blocks):
            if x.shape[-1] % 2:  # an odd length: one zero step, as a shorter motion's padding
                x = F.pad(x, (0, 1))
            lengths = code_lengths(lengths, 2)
            mask = step_mask(lengths, x.shape[-1] // 2)
            x = down(x) * mask
            for block in blocks:
                x = block(x, mask)
        return (self.out(x) * mask).transpose(1, 2)


class MotionDecoder1D(nn.Module):
    """Code vectors [B, N, D] -> frames [B, N * stride, F]."""

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.inp = nn.Conv1d(cfg.code_size, cfg.width, 3, padding=1)
        self.blocks = nn.ModuleList(
            nn.ModuleList(ResidualBlock(cfg.width, 3**d) for d in reversed(range(cfg.depth))) for _ in range(cfg.levels)
        )
        self.up = nn.ModuleList(nn.Conv1d(cfg.width, cfg.width, 3, padding=1) for _ in range(cfg.levels))
        outputs = cfg.motion_features + int(cfg.root_gate and cfg.root_gate_input == "decoder")
        self.out = nn.Sequential(nn.ReLU(), nn.Conv1d(cfg.width, outputs, 3, padding=1))

    def forward(self, vectors: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """:param lengths: [B] codes per row; the frames after ``lengths * stride`` are zeros.

        :return: [B, N * stride, F], with the decoder's root gate [B, N * stride, F + 1] (the last
            channel a per-frame logit of the root's moving).
        """
        x = vectors.transpose(1, 2)
        mask = step_mask(lengths, x.shape[-1])
        x = F.relu(self.inp(x * mask)) * mask
        for blocks, up in zip(self.blocks, self.up):
            for block in blocks:
                x = block(x, mask)
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            lengths = lengths * 2
            mask = step_mask(lengths, x.shape[-1])
            x = up(x) * mask
        return (self.out(x) * mask).transpose(1, 2)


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
    """

    codes: torch.Tensor
    counts: torch.Tensor
    posture: torch.Tensor | None = None


def mean_frame(frames: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """[B, T, F] frames with [B] lengths -> [B, F], the mean over each row's real frames."""
    mask = step_mask(lengths, frames.shape[1]).transpose(1, 2)
    return (frames * mask).sum(1) / lengths.clamp(min=1)[:, None].to(frames.dtype)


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
    (docs/experiments.md); the gate is trained by :func:`root_gate_loss`. With ``root_gate_input``
    ``codes`` the logit comes from a head of its own over the code vectors, detached, so that the
    gate's loss never reaches the encoder or the decoder (and its initialisation draws from a
    forked random state: the tokenizer trains as the ungated one does).
    """

    def __init__(self, cfg: TokenizerConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.encoder = MotionEncoder1D(cfg)
        self.codebook = EMACodebook(cfg.codes, cfg.code_size, cfg.decay, cfg.dead_after)
        self.decoder = MotionDecoder1D(cfg)
        self.gate_head = None
        if cfg.root_gate and cfg.root_gate_input == "codes":
            with torch.random.fork_rng(devices=[]):
                self.gate_head = nn.Conv1d(cfg.code_size, 1, 3, padding=1)

    def _centred(self, frames: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        if not self.cfg.posture:
            return frames, None
        posture = mean_frame(frames, lengths)
        return (frames - posture[:, None]) * step_mask(lengths, frames.shape[1]).transpose(1, 2), posture

    def _gated(
        self, decoded: torch.Tensor, lengths: torch.Tensor, vectors: torch.Tensor, counts: torch.Tensor, gate: bool
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Decoder output [B, T, F(+1)] of motions of [B] frames, from code vectors [B, N, D] of [B]
        codes -> ([B, T, F] frames about the posture, [B] root-moving logits or None); ``gate``: the
        root of a still motion set to 0."""
        if not self.cfg.root_gate:
            return decoded, None
        if self.gate_head is not None:
            mask = step_mask(counts, vectors.shape[1])  # [B, 1, N]
            per_code = self.gate_head(vectors.detach().transpose(1, 2) * mask)[:, 0] * mask[:, 0]
            logits, frames = per_code.sum(1) / mask[:, 0].sum(1).clamp(min=1), decoded
        else:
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
        centred, posture = self._centred(frames, lengths)
        quantized = self.codebook(self.encoder(centred, lengths), n)
        decoded = self.decoder(quantized.vectors, n)[:, : frames.shape[1]]
        rebuilt, root_moving = self._gated(decoded, lengths, quantized.vectors, n, gate=not self.training)
        if posture is not None:
            rebuilt = rebuilt + posture[:, None]
        return Reconstruction(rebuilt * step_mask(lengths, frames.shape[1]).transpose(1, 2), quantized, root_moving)

    @torch.no_grad()
    def encode(self, frames: torch.Tensor, lengths: torch.Tensor) -> Tokens:
        """The tokens of frames [B, T, F] with [B] lengths."""
        n = code_lengths(lengths, self.cfg.stride)
        centred, posture = self._centred(frames, lengths)
        outputs = self.encoder(centred, lengths)
        real = step_mask(n, outputs.shape[1])[:, 0, :].bool()
        codes = torch.zeros(outputs.shape[:2], dtype=torch.long, device=frames.device)
        codes[real] = self.codebook.nearest(outputs[real])
        return Tokens(codes, n, posture)

    @torch.no_grad()
    def decode(self, tokens: Tokens) -> torch.Tensor:
        """Frames [B, N * stride, F] of tokens (zeros after each row's ``counts * stride`` frames).

        :raises ValueError: when a tokenizer with ``posture`` gets tokens without one.
        """
        codes, counts = tokens.codes, tokens.counts
        vectors = self.codebook.embedding[codes] * step_mask(counts, codes.shape[1]).transpose(1, 2)
        frames, _ = self._gated(self.decoder(vectors, counts), counts * self.cfg.stride, vectors, counts, gate=True)
        if self.cfg.posture:
            if tokens.posture is None:
                raise ValueError("this tokenizer's motions need a posture (each motion's mean frame) beside the codes")
            frames = (frames + tokens.posture[:, None]) * step_mask(
                counts * self.cfg.stride, frames.shape[1]
            ).transpose(1, 2)
        return frames


def reconstruction_loss(
    rebuilt: torch.Tensor, frames: torch.Tensor, lengths: torch.Tensor, velocity_weight: float,
    velocity_features: int | None = None, beta: float | torch.Tensor = 1.0,
    feature_weights: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
    """(smooth-L1 of the frames, smooth-L1 of their frame differences), each a mean over real values.

    :param rebuilt: [B, T, F]; :param frames: [B, T, F]; :param lengths: [B].
    :param velocity_features: the differences of the first this many features only (None: all F).
    :param beta: where smooth L1 turns from squared to absolute error (z units; torch's default 1.0
        makes it a squared error for nearly every reconstruction error of a z-scored motion); a
        float, or [F] one per feature.
    :param feature_weights: [F] weights of each feature's errors in both terms (None: all 1); the
        means still divide by the number of values, so weights of 1 give the unweighted loss.
    """
    mask = step_mask(lengths, frames.shape[1]).transpose(1, 2)  # [B, T, 1]
    weights = 1.0 if feature_weights is None else feature_weights.to(frames)
    per_value = _smooth_l1(rebuilt, frames, beta) * mask * weights
    frame_loss = per_value.sum() / (mask.sum() * frames.shape[-1]).clamp(min=1)
    if velocity_weight == 0 or frames.shape[1] < 2:
        return frame_loss, frame_loss.new_zeros(())
    pair = mask[:, 1:] * mask[:, :-1]
    rebuilt, frames = rebuilt[..., :velocity_features], frames[..., :velocity_features]
    if feature_weights is not None:
        weights = weights[..., : frames.shape[-1]]
    if isinstance(beta, torch.Tensor):
        beta = beta[: frames.shape[-1]]
    diff = _smooth_l1(rebuilt.diff(dim=1), frames.diff(dim=1), beta) * pair * weights
    return frame_loss, diff.sum() / (pair.sum() * frames.shape[-1]).clamp(min=1)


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


def root_gate_loss(
    root_moving: torch.Tensor, frames: torch.Tensor, lengths: torch.Tensor, columns: int
) -> torch.Tensor:
    """Binary cross entropy of [B] root-moving logits against :func:`root_moves` of the frames."""
    target = root_moves(frames, lengths, columns).to(root_moving.dtype)
    return F.binary_cross_entropy_with_logits(root_moving, target)


def _smooth_l1(x: torch.Tensor, y: torch.Tensor, beta: float | torch.Tensor) -> torch.Tensor:
    """Elementwise smooth L1 of x - y [..., F] with one beta or [F] betas (torch's own for a float)."""
    if not isinstance(beta, torch.Tensor):
        return F.smooth_l1_loss(x, y, reduction="none", beta=beta)
    error = (x - y).abs()
    return torch.where(error < beta, 0.5 * error**2 / beta, error - 0.5 * beta)


def perplexity(codes: torch.Tensor, lengths: torch.Tensor, size: int) -> tuple[float, int]:
    """(perplexity of the code distribution, codes used) over the real steps of [B, N] codes."""
    real = step_mask(lengths, codes.shape[1])[:, 0, :].bool()
    counts = torch.bincount(codes[real], minlength=size).double()
    if counts.sum() == 0:
        return 0.0, 0
    p = counts / counts.sum()
    entropy = -(p[p > 0] * p[p > 0].log()).sum()
    return float(entropy.exp()), int((counts > 0).sum())


def with_active_flag(frames: torch.Tensor, frame_lengths: torch.Tensor) -> torch.Tensor:
    """Frames [N, T, F] with [N] active lengths -> [N, T, F+1]: the active flag appended (1, then 0)."""
    active = torch.arange(frames.shape[1], device=frames.device)[None, :] < frame_lengths[:, None]
    return torch.cat([frames, active[..., None].to(frames.dtype)], dim=-1)
