"""The LightningModule of the text-motion evaluator: contrastive training on recorded pairs,
validation retrieval (R-precision in batches of 32, as the protocol measures it)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torchmetrics import MeanMetric

from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.data.motion import pad_words
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.metrics.protocol import BATCH, r_precision
from m2l_l2m.models.evaluator import EvaluatorConfig, TextMotionEvaluator, normalized
from m2l_l2m.models.parameters import parameter_count


def same_motion_mask(motion_ids: list[str], device: torch.device | None = None) -> torch.Tensor:
    """[B, B] bool: True where rows ``i`` and ``j`` are annotations of one motion."""
    index = {motion_id: k for k, motion_id in enumerate(dict.fromkeys(motion_ids))}
    ids = torch.tensor([index[m] for m in motion_ids], device=device)
    return ids[:, None] == ids[None, :]


class EvaluatorModule(SequenceModule):
    """Trains :class:`TextMotionEvaluator` on the training split's (annotation, motion) pairs.

    The best checkpoint is the one with the best validation R-precision top 3
    (``val/r_precision_top3``), so that the judge is chosen by what it is used for.
    """

    task = "evaluator"

    def __init__(self, data_state: dict[str, Any], net: dict[str, Any] | None = None,
                 optim: dict[str, Any] | None = None) -> None:  # fmt: skip
        super().__init__()
        self.save_hyperparameters()
        self._init_common(data_state, optim)
        words = self._input_words(net)
        self.model = TextMotionEvaluator(
            EvaluatorConfig(vocab_size=len(self.vocab), motion_features=self.motion_features, **(net or {})), words
        )
        self.val_loss = MeanMetric()
        self._val_text: list[torch.Tensor] = []
        self._val_motion: list[torch.Tensor] = []

    def _embeddings(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, torch.Tensor]:
        text = self.model.text(batch.words, batch.word_lengths)
        motion = self.model.motion(batch.motion, batch.motion_lengths)
        return text, motion

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        text, motion = self._embeddings(batch)
        loss = self.model.loss(text, motion, same_motion_mask(batch.motion_ids, text.device))
        self._check_finite(loss, batch_idx, batch.motion_ids)
        self.log("train/loss", loss, prog_bar=True, batch_size=len(batch), on_step=True, on_epoch=True, sync_dist=True)
        return loss

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx != 0:
            return
        text, motion = self._embeddings(batch)
        self.val_loss.update(self.model.loss(text, motion, same_motion_mask(batch.motion_ids, text.device)),
                             weight=len(batch))  # fmt: skip
        self._val_text.append(normalized(text).cpu())
        self._val_motion.append(normalized(motion).cpu())

    def on_validation_epoch_end(self) -> None:
        if not self.val_loss.update_called:
            return
        self.log("val/loss", self.val_loss.compute(), prog_bar=True, sync_dist=True)
        self.val_loss.reset()
        text, motion = torch.cat(self._val_text).numpy(), torch.cat(self._val_motion).numpy()
        self._val_text, self._val_motion = [], []
        if len(text) >= BATCH:  # one fixed shuffle: epochs compare on the same batches
            hits = r_precision(text, motion, np.random.default_rng(0))
            for k, value in enumerate(hits, start=1):
                self.log(f"val/r_precision_top{k}", float(value), prog_bar=k == 3, sync_dist=True)
        elif not self.trainer.sanity_checking:
            monitor = getattr(self.trainer.checkpoint_callback, "monitor", None) or ""
            if monitor.startswith("val/r_precision"):
                raise ConfigError(
                    f"the validation split has {len(text)} sentences; R-precision ranks within batches of {BATCH}, "
                    f"so {monitor} cannot be measured to choose the checkpoint: use a larger corpus, or "
                    "callbacks.model_checkpoint.monitor=val/loss callbacks.model_checkpoint.mode=min"
                )

    # -- inference ----------------------------------------------------------------------------------
    def embed_texts(self, words: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Unit embeddings [B, E] of word ids [B, L] (this checkpoint's vocabulary) with [B] lengths."""
        return normalized(self.model.text(words, lengths))

    def embed_sentences(self, texts: list[str]) -> torch.Tensor:
        """Unit embeddings [B, E] of normalised sentences (words outside the vocabulary are UNK)."""
        words, lengths = pad_words([self.vocab.encode(t.split()) for t in texts])
        return self.embed_texts(words.to(self.device), lengths.to(self.device))

    def embed_motions(self, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Unit embeddings [B, E] of motions [B, T, F+1] (z-scored under this checkpoint's norm, the
        active flag last) with [B] lengths."""
        return normalized(self.model.motion(motion, lengths))

    def parameter_report(self) -> dict[str, int]:
        count = parameter_count
        return {"text": count(self.model.text), "motion": count(self.model.motion)}
