"""The LightningModule for language to motion: MDN losses, optimiser, validation round trip."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.checkpoints import load_plain_checkpoint, resolve_checkpoint_path
from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout
from m2l_l2m.decoding.config import MotionGenerationConfig
from m2l_l2m.decoding.generate import beam_generate
from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.models.l2m import RETIRED_IN, L2MConfig, LanguageToMotion, parameter_report
from m2l_l2m.models.mdn import mdn_loss
from m2l_l2m.models.retired import drop_retired
from m2l_l2m.models.steps import frame_joint_mask, frames_to_steps

log = logging.getLogger(__name__)


def load_roundtrip_describer(path: str | Path, device: torch.device | str = "cpu"):  # noqa: ANN201
    """A frozen motion-to-language module for the round trip (a checkpoint or a run folder), with
    clear errors for a wrong file."""
    path = resolve_checkpoint_path(path)
    if not path.is_file():
        raise FileNotFoundError(f"roundtrip.m2l_ckpt not found: {path}")
    checkpoint = load_plain_checkpoint(path)
    task = (checkpoint.get("m2l_l2m") or {}).get("task")
    if task != "m2l":
        raise ConfigError(f"roundtrip.m2l_ckpt must be a motion-to-language checkpoint, {path} is {task!r}")
    from m2l_l2m.lit.loading import load_module  # here: loading imports this module

    module = load_module(path, "m2l", device)
    for p in module.parameters():
        p.requires_grad_(False)
    return module


class RoundTripMixin:
    """What both language-to-motion modules share: their generated motions described by a frozen
    motion-to-language module (the round trip). The host has ``generate``, ``layout``, ``norm`` and
    ``_describer``."""

    def roundtrip(self, words: torch.Tensor, word_lengths: torch.Tensor, describer=None) -> list[list]:  # noqa: ANN001
        """Generate W motions per sentence and describe each with the frozen motion-to-language model;
        per sentence, the rank-1 description of each of its W motions, in motion rank order."""
        return self.generate_and_describe(words, word_lengths, describer)[1]

    def generate_and_describe(
        self,
        words: torch.Tensor,
        word_lengths: torch.Tensor,
        describer=None,  # noqa: ANN001 - an M2LModule
        **overrides: Any,
    ) -> tuple[SampledBeamResult, list[list]]:
        """:meth:`generate` (with its ``overrides``), and the round trip's rank-1 description of each
        generated motion."""
        describer = describer or self._describer
        if describer is None:
            raise ConfigError("the round trip needs roundtrip.m2l_ckpt: a motion-to-language checkpoint")
        describer.to(words.device)
        result = self.generate(words, word_lengths, **overrides)
        b, w, steps, features = result.frames.shape
        frames = result.frames.reshape(b * w, steps, features)
        lengths = result.lengths.reshape(-1).clamp(min=1)
        frames = reader_input(frames, self.layout, self.norm, describer.layout, describer.norm)
        described = describer.describe(frames, lengths)
        return result, [[described[i * w + k][0] for k in range(w)] for i in range(b)]


RETIRED_MODULE_OPTIONS = {"loss": "surrogate", "scheduled_sampling": 0.0, "scheduled_sampling_mode": "parallel",
                          "kl_weight": 1.0}  # fmt: skip
"""``model.*`` options measured without a gain (docs/models.md, "Retired options"), with the value at
which each did nothing: what older checkpoints hold (the last commit that has them: ``RETIRED_IN``)."""
RETIRED_GENERATION_OPTIONS = {"latent_scale": 1.0}


class L2MModule(RoundTripMixin, SequenceModule):
    """Trains :class:`LanguageToMotion` with the paper's surrogate loss; every
    ``roundtrip_every_n_epochs`` epochs (with a ``roundtrip_m2l_ckpt``) the validation hook generates
    W motions per validation sentence, describes each with the frozen motion-to-language model and
    logs BLEU per rank (``val/rt_bleu_rankK``).

    :param generation: :class:`~m2l_l2m.decoding.config.MotionGenerationConfig`'s fields.
    :param beta_nll: > 0: each joint dimension's training loss times sigma^(2 beta) (beta-NLL).
    :param word_lexicon: ``wordnet``: a word outside the training words is read as the training
        word WordNet puts nearest (:mod:`~m2l_l2m.data.lexicon`); None: as it is.
    :param retired: options of older checkpoints (:data:`RETIRED_MODULE_OPTIONS`), accepted at the
        value at which they did nothing.
    """

    task = "l2m"

    def __init__(
        self,
        data_state: dict[str, Any],
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        generation: dict[str, Any] | None = None,
        roundtrip_m2l_ckpt: str | None = None,
        roundtrip_every_n_epochs: int = 1,
        roundtrip_max_sentences: int | None = 64,
        beta_nll: float = 0.0,
        word_lexicon: str | None = None,
        **retired: Any,
    ) -> None:
        super().__init__()
        unknown = sorted(set(retired) - set(RETIRED_MODULE_OPTIONS))
        if unknown:
            raise TypeError(f"unknown language-to-motion option(s): {', '.join(unknown)}")
        drop_retired(retired, RETIRED_MODULE_OPTIONS, "model.", RETIRED_IN)
        if not 0.0 <= beta_nll <= 1.0:
            raise ConfigError(f"model.beta_nll must be in [0, 1], got {beta_nll}")
        self.beta_nll = beta_nll
        self.save_hyperparameters()
        self._init_common(data_state, optim)
        words = self._input_words(net)
        self.use_word_lexicon(word_lexicon)
        cfg = L2MConfig.from_options(len(self.vocab), self.motion_features, **dict(net or {}))
        self.model = LanguageToMotion(cfg, words)
        given = drop_retired(dict(generation or {}), RETIRED_GENERATION_OPTIONS, "model.generation.", RETIRED_IN)
        self.generation_config = MotionGenerationConfig.from_dict(given)  # refused here, not epochs later
        self._store_settings("generation", self.generation_config)
        if self.generation_config.end == "duration" and self.model.duration is None:
            raise ConfigError("model.generation.end=duration needs a duration head (model.net.duration_head=true)")
        self.roundtrip_every = roundtrip_every_n_epochs
        self.roundtrip_max = roundtrip_max_sentences
        self.rt_bleu = RankedBleu(self.generation_config.width)
        # means over every frame of the split: torchmetrics means weighted by the batch's frame count
        # do not depend on how the split is cut into batches or shared between DDP ranks
        self.val_joint_loss, self.val_flag_loss, self.val_duration_loss = MeanMetric(), MeanMetric(), MeanMetric()
        self._describer = None
        if roundtrip_m2l_ckpt:
            # kept out of the module tree: not trained, not saved in this checkpoint
            object.__setattr__(self, "_describer", load_roundtrip_describer(roundtrip_m2l_ckpt))
            check_readable(self.layout, self._describer.layout)  # before training, not at the first round trip
        self._rt_seen = 0

    def parameter_report(self) -> dict[str, int]:
        return parameter_report(self.model)

    # -- steps --------------------------------------------------------------------------------------
    def _losses(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """(joint loss per active frame, flag loss per step, duration loss or None) of a batch,
        teacher-forced; the duration loss is the squared error of the predicted log length."""
        cfg = self.model.cfg
        frame_lengths = batch.motion_lengths.to(batch.motion.device)
        motion, step_lengths = frames_to_steps(batch.motion, frame_lengths, cfg.reduction)
        b, steps, features = motion.shape
        targets = torch.cat([motion, motion.new_zeros(b, 1, features)], dim=1)  # + the terminal step
        context = self.model.encode(batch.words, batch.word_lengths)
        params = self.model.decode(context, motion, step_lengths)
        duration_loss = None
        if self.model.duration is not None:
            log_length = frame_lengths.clamp(min=1).to(context.dtype).log()
            duration_loss = ((self.model.predict_log_length(context) - log_length) ** 2).mean()
        t = torch.arange(steps + 1, device=targets.device)[None, :]
        flag_mask = t <= step_lengths[:, None]
        if cfg.reduction == 1:
            joint_mask = t < step_lengths[:, None]
        else:
            joint_mask = frame_joint_mask(frame_lengths, steps + 1, cfg.reduction, cfg.joints)
        # beta-NLL in training only: validation keeps the paper's loss, by which checkpoints are chosen
        beta = self.beta_nll if self.training else 0.0
        joint_loss, flag_loss = mdn_loss(params, targets, joint_mask, flag_mask, "surrogate", cfg.reduction, beta)
        return joint_loss, flag_loss, duration_loss

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        joint_loss, flag_loss, duration_loss = self._losses(batch)
        loss = joint_loss + flag_loss + (duration_loss if duration_loss is not None else 0.0)
        self._check_finite(loss, batch_idx, batch.motion_ids)
        n = len(batch)
        self.log("train/loss", loss, prog_bar=True, batch_size=n, on_step=True, on_epoch=True, sync_dist=True)
        self.log("train/joint_loss", joint_loss, batch_size=n, on_epoch=True, sync_dist=True)
        self.log("train/flag_loss", flag_loss, batch_size=n, on_epoch=True, sync_dist=True)
        if duration_loss is not None:
            self.log("train/duration_loss", duration_loss, batch_size=n, on_epoch=True, sync_dist=True)
        return loss

    def _roundtrip_due(self) -> bool:
        return self._describer is not None and self.epoch_due(self.roundtrip_every)

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx != 0:
            return  # the motions view serves motion to language
        joint_loss, flag_loss, duration_loss = self._losses(batch)
        n = len(batch)
        if duration_loss is not None:
            self.val_duration_loss.update(duration_loss, weight=n)
        frames = batch.motion_lengths.to(joint_loss).sum()
        self.val_joint_loss.update(joint_loss, weight=frames)  # over active frames
        self.val_flag_loss.update(flag_loss, weight=frames + n)  # active frames and each first inactive one
        if self._roundtrip_due() and (self.roundtrip_max is None or self._rt_seen < self.roundtrip_max):
            self._rt_seen += n
            ranked = self.roundtrip(batch.words, batch.word_lengths)
            self.rt_bleu.update([[d.text for d in r] for r in ranked], batch.references)

    def on_validation_epoch_end(self) -> None:
        self._rt_seen = 0
        if self.val_joint_loss.update_called:
            # computed from sums over ranks: the same on every rank, which sync_dist's mean keeps
            joint, flag = self.val_joint_loss.compute(), self.val_flag_loss.compute()
            self.log("val/loss", joint + flag, prog_bar=True, sync_dist=True)
            self.log("val/joint_loss", joint, sync_dist=True)
            self.log("val/flag_loss", flag, sync_dist=True)
            self.val_joint_loss.reset()
            self.val_flag_loss.reset()
        if self.val_duration_loss.update_called:
            self.log("val/duration_loss", self.val_duration_loss.compute(), sync_dist=True)
            self.val_duration_loss.reset()
        if not self.rt_bleu.updated:
            return
        for k, value in enumerate(self.rt_bleu.compute(), start=1):  # summed counts: the same on every rank
            self.log(f"val/rt_bleu_rank{k}", value, prog_bar=k == 1, sync_dist=True)
        self.rt_bleu.reset()

    # -- inference ----------------------------------------------------------------------------------
    @property
    def generation(self) -> dict[str, Any]:
        """The generation settings as a dict (:class:`~m2l_l2m.decoding.config.MotionGenerationConfig`)."""
        return self.generation_config.to_dict()

    def configure_generation(self, **overrides: Any) -> None:
        """Change the generation settings (None values leave a setting as it is), validated.

        :raises ConfigError: naming an unknown key or a bad value.
        """
        self._store_settings("generation", self.generation_config.replace(**overrides))

    def generate(self, words: torch.Tensor, word_lengths: torch.Tensor, **overrides: Any) -> SampledBeamResult:
        """W ranked motions per sentence (z-scored, 10 Hz), in eval mode; ``overrides`` change this
        call's settings only."""
        cfg = self.generation_config.replace(**overrides)
        was_training = self.model.training
        self.model.eval()
        try:
            return beam_generate(self.model, words, word_lengths, cfg)
        finally:
            self.model.train(was_training)


def check_readable(layout: MotionLayout, reader_layout: MotionLayout) -> None:
    """:raises ConfigError: when a model that reads generated motions (the round trip's describer, the
    protocol's evaluator) with ``reader_layout`` reads columns that a generator with ``layout`` does
    not write (a root block, other joints)."""
    if reader_layout.joints != layout.joints:
        raise ConfigError("the round trip's motion-to-language checkpoint reads other joints than this model writes")
    if reader_layout.has_root and not layout.has_root:
        raise ConfigError("the round trip's motion-to-language checkpoint was trained with data.root_features=true, "
                         "this language-to-motion model without: train both the same way")  # fmt: skip


def reader_input(
    frames: torch.Tensor, layout: MotionLayout, norm: NormStats, reader_layout: MotionLayout, reader_norm: NormStats
) -> torch.Tensor:
    """Generated frames [N, T, F+1] (z-scores under ``norm`` + flag) as a model that reads them (the
    round trip's describer, the protocol's evaluator) takes them: [N, T, F'+1] under ``reader_norm``.
    A root block the reader does not read is dropped.

    :raises ConfigError: when the reader reads columns that the generator does not write (a root
        block, other joints).
    """
    check_readable(layout, reader_layout)
    if layout.has_root and not reader_layout.has_root:
        keep = len(layout.joints)
        frames = torch.cat([frames[..., :keep], frames[..., -1:]], dim=-1)
        norm = NormStats(norm.mean[:keep], norm.std[:keep])
    return _renormalise(frames, norm, reader_norm)


def _renormalise(frames: torch.Tensor, source: NormStats, target: NormStats) -> torch.Tensor:
    """Z-scores under ``source`` statistics -> z-scores under ``target`` (flag column unchanged)."""
    if source.mean.tolist() == target.mean.tolist() and source.std.tolist() == target.std.tolist():
        return frames
    radians = source.denormalize(frames[..., :-1])
    mean = torch.as_tensor(target.mean, device=frames.device)
    std = torch.as_tensor(target.std, device=frames.device)
    active = frames[..., -1:]
    return torch.cat([((radians - mean) / std) * active, active], dim=-1)
