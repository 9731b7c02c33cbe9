"""The LightningModule for motion to language: losses, optimiser, validation beam decoding and BLEU."""

from __future__ import annotations

import logging
from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.data.synthetic.language import step_accuracy
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import Description, describe, describe_motions
from m2l_l2m.decoding.segment_describe import describe_by_steps
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.models.attention import length_mask
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.models.m2l_parameters import parameter_report
from m2l_l2m.models.word_loss import masked_cross_entropy

log = logging.getLogger(__name__)


class M2LModule(SequenceModule):
    """Trains :class:`MotionToLanguage`; every ``bleu_every_n_epochs`` epochs the validation
    hook decodes each validation motion once and logs corpus BLEU-4 per rank.

    :param data_state: the DataModule's ``checkpoint_state()`` (vocabulary, normalisation
        statistics, data config): saved in every checkpoint, so it needs nothing else.
    :param net: model sizes (see :class:`M2LConfig`).
    :param optim: NAdam settings (``lr``, ``betas``, ``weight_decay``).
    :param decoding: :class:`~m2l_l2m.decoding.config.DescriptionConfig`'s fields (beam ``width``,
        ``max_length``, ``length_penalty``, ``steps``).
    :param step_weight: with ``net.step_head``, the weight of its loss (where the steps start, or
        each frame's step kind) beside the words' cross entropy.
    """

    task = "m2l"

    def __init__(
        self,
        data_state: dict[str, Any],
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        decoding: dict[str, Any] | None = None,
        bleu_every_n_epochs: int = 1,
        log_examples: int = 8,
        step_weight: float = 1.0,
    ) -> None:
        super().__init__()
        self.decoding_config = DescriptionConfig.from_dict(decoding)  # refused here, not epochs later
        self.save_hyperparameters()
        self._store_settings("decoding", self.decoding_config)
        self._init_common(data_state, optim)
        net = {"step_kinds": len(data_state.get("step_kinds", ())), **(net or {})}
        cfg = M2LConfig(vocab_size=len(self.vocab), motion_features=self.motion_features, **net)
        self.model = MotionToLanguage(cfg, self._word_table(net, extend=False))
        self.bleu_every_n_epochs, self.step_weight = bleu_every_n_epochs, step_weight
        self.log_examples = log_examples
        self.val_bleu = RankedBleu(self.decoding_config.width)
        # mean over every target word of the split: a torchmetrics mean weighted by the batch's word
        # count does not depend on how the split is cut into batches or shared between DDP ranks
        self.val_loss = MeanMetric()
        self.val_step_loss = MeanMetric()  # the step head's, where there is one
        self._examples: list[dict[str, Any]] = []
        self._rank1: dict[str, str] = {}  # validation motion id -> rank-1 description (steps in order)

    # -- steps --------------------------------------------------------------------------------------
    def _loss(self, batch: MotionLanguageBatch) -> torch.Tensor:
        """The words' cross entropy, plus with the step head ``step_weight`` times its loss."""
        words, head = self._losses(batch)
        return words if head is None else words + self.step_weight * head

    def _losses(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The words' cross entropy, and with the step head its own loss (on where the steps start,
        on each frame's step kind, or both), else None."""
        logits, starts = self.model.teacher_forced(batch.motion, batch.motion_lengths, batch.words[:, :-1])
        loss = masked_cross_entropy(logits, batch.words[:, 1:], batch.word_lengths - 1)
        if starts is None:
            return loss, None
        frames = starts.shape[:2]
        kinds = batch.frame_kinds if batch.frame_kinds is not None else torch.full(frames, -1)
        truth = batch.step_starts if batch.step_starts is not None else torch.zeros(frames)
        mask = length_mask(batch.motion_lengths.to(starts.device), frames[1])
        return loss, self.model.step_head.loss(starts, truth.to(starts), kinds.to(starts.device), mask)

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        loss = self._loss(batch)
        self._check_finite(loss, batch_idx, batch.motion_ids)
        self.log("train/loss", loss, prog_bar=True, batch_size=len(batch), on_step=True, on_epoch=True, sync_dist=True)
        return loss

    def _decoding_due(self) -> bool:
        return self.epoch_due(self.bleu_every_n_epochs)

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx == 0:
            # val/loss (what the checkpoint is chosen by) is the words' alone; the step head's has a
            # course of its own (docs/steps.md: chosen by the sum, a describer of an earlier epoch)
            loss, head = self._losses(batch)
            self.val_loss.update(loss, weight=(batch.word_lengths - 1).sum().to(loss))
            self.log("val/loss", self.val_loss, prog_bar=True, add_dataloader_idx=False)
            if head is not None:
                self.val_step_loss.update(head, weight=len(batch))
                self.log("val/step_loss", self.val_step_loss, add_dataloader_idx=False)
            return
        if not self._decoding_due():
            return
        ranked = self.describe(batch.motion, batch.motion_lengths)
        self.val_bleu.update([[d.text for d in r] for r in ranked], batch.references)
        for motion_id, refs, r in zip(batch.motion_ids, batch.references, ranked):
            self._rank1[motion_id] = r[0].text
            if len(self._examples) < self.log_examples:
                self._examples.append({"id": motion_id, "references": refs, "hypotheses": r})

    def on_validation_epoch_end(self) -> None:
        if not self.val_bleu.updated:
            return
        # n-gram counts are summed over ranks, so every rank holds the same BLEU: the mean over
        # ranks (sync_dist) leaves it as it is
        for k, value in enumerate(self.val_bleu.compute(), start=1):
            self.log(f"val/bleu_rank{k}", value, prog_bar=k == 1, sync_dist=True)
        self.val_bleu.reset()
        self._log_steps_in_order()
        self._log_examples()

    def _log_steps_in_order(self) -> None:
        """``val/steps_in_order``: the share of validation motions of several steps (synthetic
        corpus) whose rank-1 description names their steps in order (this rank's motions)."""
        rank1, self._rank1 = self._rank1, {}
        corpus = getattr(getattr(self.trainer, "datamodule", None), "corpus", None)
        if corpus is None or not rank1:
            return
        position = {motion_id: i for i, motion_id in enumerate(corpus.motion_ids)}
        truths = [(corpus.meta[position[m]].get("synthetic") or {}) if m in position else {} for m in rank1]
        if not any(t.get("steps") for t in truths):
            return
        accuracy = step_accuracy(list(rank1.values()), truths)["seen"]  # validation holds seen orders only
        if accuracy["in_order"] is not None:
            self.log("val/steps_in_order", accuracy["in_order"], sync_dist=True)

    def _log_examples(self) -> None:
        rows = [
            [e["id"], " | ".join(e["references"]), rank, d.text, round(d.log_prob, 3)]
            for e in self._examples
            for rank, d in enumerate(e["hypotheses"], start=1)
        ]
        self._examples = []
        if not rows or self.trainer.global_rank != 0:
            return
        columns = ["motion", "references", "rank", "description", "log_prob"]
        for logger in self.loggers:
            if hasattr(logger, "log_text"):
                logger.log_text(key="val/examples", columns=columns, data=rows)
        first = rows[0]
        log.info("epoch %d, motion %s: %r (refs: %s)", self.current_epoch, first[0], first[3], first[1])

    # -- inference ----------------------------------------------------------------------------------
    @property
    def decoding(self) -> dict[str, Any]:
        """The decoding settings as a dict (:class:`~m2l_l2m.decoding.config.DescriptionConfig`)."""
        return self.decoding_config.to_dict()

    def configure_decoding(self, **overrides: Any) -> None:
        """Change the decoding settings (None values leave a setting as it is), validated.

        :raises ConfigError: naming an unknown key or a bad value.
        """
        self._store_settings("decoding", self.decoding_config.replace(**overrides))

    def describe(self, motion: torch.Tensor, motion_lengths: torch.Tensor, **overrides: Any) -> list[list[Description]]:
        """Ranked descriptions for a batch of motions [B, T, J+1] (z-scored) with lengths [B]; with
        a step head (and ``decoding.steps=segments``) a motion it cuts is described a step at a time."""
        cfg = self.decoding_config.replace(**overrides)
        whole = describe(self.model, motion, motion_lengths, self.vocab, cfg)
        if cfg.steps != "segments" or self.model.step_head is None:
            return whole
        motions = [motion[i, : int(n), :-1] for i, n in enumerate(motion_lengths)]
        return describe_by_steps(self.model, motions, whole, self.vocab, cfg)

    def describe_many(
        self, motions: list[torch.Tensor], batch_size: int = 128, **overrides: Any
    ) -> list[list[Description]]:
        """Ranked descriptions of many motions, each [T_i, J] (z-scored, no flag), in their order:
        batched by length and decoded side by side (:func:`~m2l_l2m.decoding.describe.describe_many`)."""
        cfg = self.decoding_config.replace(**overrides)
        whole = describe_motions(self.model, motions, self.vocab, batch_size, cfg)
        if cfg.steps != "segments" or self.model.step_head is None:
            return whole
        return describe_by_steps(self.model, motions, whole, self.vocab, cfg, batch_size)

    def parameter_report(self) -> dict[str, int]:
        return parameter_report(self.model)
