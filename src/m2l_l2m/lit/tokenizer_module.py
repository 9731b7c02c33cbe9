"""The LightningModule of the motion tokenizer: reconstruction losses, codebook usage."""

from __future__ import annotations

from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.models.tokenizer import (
    MotionTokenizer,
    TokenizerConfig,
    Tokens,
    code_lengths,
    perplexity,
    reconstruction_loss,
    root_gate_loss,
    step_mask,
    with_active_flag,
)


class TokenizerModule(SequenceModule):
    """Trains :class:`MotionTokenizer` on the corpus's motions (the joints and any root block; the
    active flag is the length, which the tokens carry by their count).

    :param net: sizes and codebook settings (:class:`TokenizerConfig`).
    :param velocity_weight: weight of the frame-difference loss beside the frames' smooth L1.
    :param velocity_on: ``all`` features or the ``joints`` alone (not the root block) in that loss.
    :param loss_beta: where both smooth-L1 terms turn from squared to absolute error (z units).
    :param root_weight: weight of the root block's errors in both terms (the joints' are 1).
    :param root_beta: the root block's own ``loss_beta`` (None: the same as the joints').
    :param root_gate_weight: weight of the root gate's cross entropy (with ``net.root_gate``).
    """

    task = "tokenizer"

    def __init__(
        self,
        data_state: dict[str, Any],
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        velocity_weight: float = 0.5,
        velocity_on: str = "all",
        loss_beta: float = 1.0,
        root_weight: float = 1.0,
        root_beta: float | None = None,
        root_gate_weight: float = 0.1,
    ) -> None:
        super().__init__()
        if velocity_weight < 0:
            raise ConfigError(f"model.velocity_weight must be >= 0, got {velocity_weight}")
        if loss_beta <= 0:
            raise ConfigError(f"model.loss_beta must be > 0, got {loss_beta}")
        if root_weight < 0:
            raise ConfigError(f"model.root_weight must be >= 0, got {root_weight}")
        if root_beta is not None and root_beta <= 0:
            raise ConfigError(f"model.root_beta must be > 0 (or null: loss_beta), got {root_beta}")
        if root_gate_weight < 0:
            raise ConfigError(f"model.root_gate_weight must be >= 0, got {root_gate_weight}")
        if velocity_on not in ("all", "joints"):
            raise ConfigError(f"model.velocity_on must be all or joints, got {velocity_on!r}")
        self.save_hyperparameters()
        self._init_common(data_state, optim)
        self.model = MotionTokenizer(TokenizerConfig(**dict(net or {}, motion_features=self.layout.width,
                                                            root_columns=len(self.layout.root))))  # fmt: skip
        self.root_gate_weight = root_gate_weight
        self.velocity_weight = velocity_weight
        self.velocity_features = len(self.layout.joints) if velocity_on == "joints" else None
        joints = len(self.layout.joints)  # the root block follows, where the layout has one
        weights = torch.ones(self.layout.width)
        weights[joints:] = root_weight
        self.register_buffer("feature_weights", weights, persistent=False)
        self.loss_beta = loss_beta
        betas = None  # one beta per feature only where the root block has its own (a buffer: it moves with the module)
        if root_beta is not None and root_beta != loss_beta and self.layout.has_root:
            betas = torch.full((self.layout.width,), float(loss_beta))
            betas[joints:] = root_beta
        self.register_buffer("feature_betas", betas, persistent=False)
        self.val_frame_loss, self.val_velocity_loss = MeanMetric(), MeanMetric()
        self._val_codes: list[torch.Tensor] = []

    @property
    def smooth_l1_beta(self) -> float | torch.Tensor:
        """``loss_beta``, or [F] betas where the root block has its own (``root_beta``)."""
        return self.loss_beta if self.feature_betas is None else self.feature_betas

    def _losses(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, ...]:
        """(frame loss, velocity loss, commitment loss, root gate loss (0 without a gate), codes
        [B, N]) of a batch."""
        frames, lengths = batch.motion[..., :-1], batch.motion_lengths.to(batch.motion.device)
        rebuilt, quantized, root_moving = self.model(frames, lengths)
        frame_loss, velocity_loss = reconstruction_loss(rebuilt, frames, lengths, self.velocity_weight,
                                                        self.velocity_features, self.smooth_l1_beta,
                                                        self.feature_weights)  # fmt: skip
        gate_loss = frame_loss.new_zeros(()) if root_moving is None else \
            root_gate_loss(root_moving, frames, lengths, self.model.cfg.root_columns)  # fmt: skip
        return frame_loss, velocity_loss, quantized.commitment, gate_loss, quantized.codes

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        frame_loss, velocity_loss, commitment, gate_loss, _ = self._losses(batch)
        loss = frame_loss + self.velocity_weight * velocity_loss + self.model.cfg.commitment * commitment
        if self.model.cfg.root_gate:
            loss = loss + self.root_gate_weight * gate_loss
            self.log("train/root_gate_loss", gate_loss, batch_size=len(batch), on_epoch=True, sync_dist=True)
        self._check_finite(loss, batch_idx, batch.motion_ids)
        n = len(batch)
        self.log("train/loss", loss, prog_bar=True, batch_size=n, on_step=True, on_epoch=True, sync_dist=True)
        self.log("train/frame_loss", frame_loss, batch_size=n, on_epoch=True, sync_dist=True)
        self.log("train/commitment", commitment, batch_size=n, on_epoch=True, sync_dist=True)
        return loss

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx != 0:
            return  # the motions view serves motion to language
        frame_loss, velocity_loss, _, _, codes = self._losses(batch)
        frames = batch.motion_lengths.sum().to(frame_loss)
        self.val_frame_loss.update(frame_loss, weight=frames)
        self.val_velocity_loss.update(velocity_loss, weight=frames)
        real = step_mask(code_lengths(batch.motion_lengths, self.model.cfg.stride), codes.shape[1])[:, 0].bool()
        self._val_codes.append(codes.cpu()[real])

    def on_validation_epoch_end(self) -> None:
        if not self.val_frame_loss.update_called:
            return
        frame, velocity = self.val_frame_loss.compute(), self.val_velocity_loss.compute()
        self.log("val/loss", frame + self.velocity_weight * velocity, prog_bar=True, sync_dist=True)
        self.log("val/frame_loss", frame, sync_dist=True)
        self.log("val/velocity_loss", velocity, sync_dist=True)
        self.val_frame_loss.reset()
        self.val_velocity_loss.reset()
        codes = torch.cat(self._val_codes) if self._val_codes else torch.zeros(0, dtype=torch.long)
        self._val_codes = []
        value, used = perplexity(codes[None], torch.tensor([codes.numel()]), self.model.cfg.codes)
        self.log("val/perplexity", value, sync_dist=True)
        self.log("val/codes_used", float(used), sync_dist=True)

    # -- inference ----------------------------------------------------------------------------------
    def encode(self, motion: torch.Tensor, lengths: torch.Tensor) -> Tokens:
        """The tokens of z-scored motions [B, T, F+1] (the active flag last) with [B] lengths."""
        return self.model.encode(motion[..., :-1], lengths.to(motion.device))

    def decode(self, tokens: Tokens) -> torch.Tensor:
        """Z-scored motions [B, N * stride, F+1] (the flag 1 at every frame of a code, 0 after)."""
        return with_active_flag(self.model.decode(tokens), tokens.counts * self.model.cfg.stride)

    def parameter_report(self) -> dict[str, int]:
        count = lambda m: sum(p.numel() for p in m.parameters())  # noqa: E731
        return {"encoder": count(self.model.encoder), "decoder": count(self.model.decoder),
                "codebook": self.model.codebook.embedding.numel()}  # fmt: skip
