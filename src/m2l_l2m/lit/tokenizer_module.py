"""The LightningModule of the motion tokenizer: reconstruction losses, codebook usage."""

from __future__ import annotations

from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.models.masks import code_lengths, step_mask
from m2l_l2m.models.parameters import parameter_count
from m2l_l2m.models.quantizer import perplexity
from m2l_l2m.models.retired import RETIRED_IN, drop_retired
from m2l_l2m.models.tokenizer import MotionTokenizer, TokenizerConfig, Tokens, with_active_flag
from m2l_l2m.models.tokenizer_losses import reconstruction_loss, root_gate_loss

RETIRED_MODULE_OPTIONS = {"velocity_on": "all", "loss_beta": 1.0, "root_weight": 1.0, "root_beta": None}
"""``model.*`` options measured without a gain (docs/models.md, "Retired options"), with the value at
which each did nothing: what older checkpoints hold."""


class TokenizerModule(SequenceModule):
    """Trains :class:`MotionTokenizer` on the corpus's motions (the joints and any root block; the
    active flag is the length, which the tokens carry by their count).

    :param net: sizes and codebook settings (:class:`TokenizerConfig`).
    :param velocity_weight: weight of the frame-difference loss beside the frames' smooth L1.
    :param root_gate_weight: weight of the root gate's cross entropy (with ``net.root_gate``).
    :param retired: options of older checkpoints (:data:`RETIRED_MODULE_OPTIONS`), accepted at the
        value at which they did nothing.
    """

    task = "tokenizer"

    def __init__(
        self,
        data_state: dict[str, Any],
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        velocity_weight: float = 0.5,
        root_gate_weight: float = 0.1,
        **retired: Any,
    ) -> None:
        super().__init__()
        unknown = sorted(set(retired) - set(RETIRED_MODULE_OPTIONS))
        if unknown:
            raise TypeError(f"unknown tokenizer option(s): {', '.join(unknown)}")
        drop_retired(retired, RETIRED_MODULE_OPTIONS, "model.", RETIRED_IN)
        if velocity_weight < 0:
            raise ConfigError(f"model.velocity_weight must be >= 0, got {velocity_weight}")
        if root_gate_weight < 0:
            raise ConfigError(f"model.root_gate_weight must be >= 0, got {root_gate_weight}")
        self.save_hyperparameters()
        self._init_common(data_state, optim)
        sizes = dict(net or {}, motion_features=self.layout.width, root_columns=len(self.layout.root))
        self.model = MotionTokenizer(TokenizerConfig.from_options(**sizes))
        self.root_gate_weight = root_gate_weight
        self.velocity_weight = velocity_weight
        self.val_frame_loss, self.val_velocity_loss = MeanMetric(), MeanMetric()
        self._val_codes: list[torch.Tensor] = []

    def _losses(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, ...]:
        """(frame loss, velocity loss, commitment loss, root gate loss (0 without a gate), codes
        [B, N]) of a batch."""
        frames, lengths = batch.motion[..., :-1], batch.motion_lengths.to(batch.motion.device)
        rebuilt, quantized, root_moving = self.model(frames, lengths)
        frame_loss, velocity_loss = reconstruction_loss(rebuilt, frames, lengths, self.velocity_weight)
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
        count = parameter_count
        return {"encoder": count(self.model.encoder), "decoder": count(self.model.decoder),
                "codebook": self.model.codebook.embedding.numel()}  # fmt: skip
