"""The LightningModule for language to motion: MDN losses, optimiser, validation round trip."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.checkpoints import load_module, load_plain_checkpoint, resolve_checkpoint_path
from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout
from m2l_l2m.decoding.beam import SampledBeamResult
from m2l_l2m.decoding.generate import beam_generate
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion, SentenceEncoding, parameter_report
from m2l_l2m.models.mdn import MixtureParams, mdn_loss, sample_frames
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
        raise ValueError(f"roundtrip.m2l_ckpt must be a motion-to-language checkpoint, {path} is {task!r}")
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
            raise ValueError("the round trip needs roundtrip.m2l_ckpt: a motion-to-language checkpoint")
        describer.to(words.device)
        result = self.generate(words, word_lengths, **overrides)
        b, w, steps, features = result.frames.shape
        frames = result.frames.reshape(b * w, steps, features)
        lengths = result.lengths.reshape(-1).clamp(min=1)
        frames = judge_input(frames, self.layout, self.norm, describer.layout, describer.norm)
        described = describer.describe(frames, lengths)
        return result, [[described[i * w + k][0] for k in range(w)] for i in range(b)]


class L2MModule(RoundTripMixin, SequenceModule):
    """Trains :class:`LanguageToMotion`; every ``roundtrip_every_n_epochs`` epochs (with a
    ``roundtrip_m2l_ckpt``) the validation hook generates W motions per validation sentence,
    describes each with the frozen motion-to-language model and logs BLEU per rank (``val/rt_bleu_rankK``).

    :param loss: ``surrogate`` (the paper's L~) or ``exact`` (log-sum-exp mixture likelihood).
    :param generation: ``width`` W, ``samples`` S per hypothesis and step, ``max_length`` (10 Hz steps),
        ``seed`` and the options of :func:`~m2l_l2m.decoding.generate.beam_generate`
        (``temperature``, ``sigma_scale``, ``shared_noise``, ``length_normalised``, ``end``).
    :param scheduled_sampling: probability that a teacher-forced previous step is replaced by a
        sample of the model's own prediction for it; 0 is the paper's pure teacher forcing.
    :param scheduled_sampling_mode: ``parallel`` (Duckworth et al. 2019: one extra teacher-forced
        pass without gradients gives the predictions) or ``sequential`` (Bengio et al. 2015: the
        decoder runs step by step and a replaced input is a sample of its own free-running output).
    """

    task = "l2m"

    def __init__(
        self,
        data_state: dict[str, Any],
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        loss: str = "surrogate",
        generation: dict[str, Any] | None = None,
        roundtrip_m2l_ckpt: str | None = None,
        roundtrip_every_n_epochs: int = 1,
        roundtrip_max_sentences: int | None = 64,
        scheduled_sampling: float = 0.0,
        scheduled_sampling_mode: str = "parallel",
        kl_weight: float = 1.0,
        beta_nll: float = 0.0,
    ) -> None:
        super().__init__()
        if loss not in ("surrogate", "exact"):
            raise ValueError(f"model.loss must be 'surrogate' or 'exact', got {loss!r}")
        if not 0.0 <= scheduled_sampling <= 1.0:
            raise ValueError(f"model.scheduled_sampling must be in [0, 1], got {scheduled_sampling}")
        if scheduled_sampling_mode not in ("parallel", "sequential"):
            raise ValueError(
                f"model.scheduled_sampling_mode must be 'parallel' or 'sequential', got {scheduled_sampling_mode!r}"
            )
        if kl_weight < 0:
            raise ValueError(f"model.kl_weight must be >= 0, got {kl_weight}")
        if not 0.0 <= beta_nll <= 1.0 or (beta_nll and loss != "surrogate"):
            raise ValueError(f"model.beta_nll must be in [0, 1], with model.loss=surrogate; got {beta_nll} and "
                             f"{loss!r}")  # fmt: skip
        self.beta_nll = beta_nll
        self.scheduled_sampling = scheduled_sampling
        self.kl_weight = kl_weight
        self.scheduled_sampling_mode = scheduled_sampling_mode
        self.save_hyperparameters()
        self._init_common(data_state, optim)
        cfg = L2MConfig(vocab_size=len(self.vocab), motion_features=self.motion_features, **(net or {}))
        self.model = LanguageToMotion(cfg)
        self.loss_kind = loss
        defaults = {"width": 5, "samples": 10, "max_length": 300, "seed": 0, "temperature": 1.0,
                    "length_normalised": False, "end": "flag", "sigma_scale": 1.0,
                    "shared_noise": False, "latent_scale": 1.0}  # fmt: skip
        self.generation = {**defaults, **(generation or {})}
        self.roundtrip_every = roundtrip_every_n_epochs
        self.roundtrip_max = roundtrip_max_sentences
        self.rt_bleu = RankedBleu(self.generation["width"])
        # means over every frame of the split: torchmetrics means weighted by the batch's frame count
        # do not depend on how the split is cut into batches or shared between DDP ranks
        self.val_joint_loss, self.val_flag_loss, self.val_duration_loss = MeanMetric(), MeanMetric(), MeanMetric()
        self.val_kl = MeanMetric()
        self._describer = None
        if roundtrip_m2l_ckpt:
            # kept out of the module tree: not trained, not saved in this checkpoint
            object.__setattr__(self, "_describer", load_roundtrip_describer(roundtrip_m2l_ckpt))
            check_judge(self.layout, self._describer.layout)  # before training, not at the first round trip
        self._rt_seen = 0

    def parameter_report(self) -> dict[str, int]:
        return parameter_report(self.model)

    # -- steps --------------------------------------------------------------------------------------
    def _losses(
        self, batch: MotionLanguageBatch
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
        """(joint loss per active frame, flag loss per step, duration loss or None, latent KL per
        active frame or None) of a batch, teacher-forced; the duration loss is the squared error of
        the predicted log length. With a latent the decoder reads z drawn from its posterior given
        the recorded motion (its mean outside training), and the KL to the sentence's prior is the
        other half of the evidence bound."""
        cfg = self.model.cfg
        frame_lengths = batch.motion_lengths.to(batch.motion.device)
        motion, step_lengths = frames_to_steps(batch.motion, frame_lengths, cfg.reduction)
        b, steps, features = motion.shape
        targets = torch.cat([motion, motion.new_zeros(b, 1, features)], dim=1)  # + the terminal step
        sentence = encoding = self.model.encode(batch.words, batch.word_lengths)
        kl = None
        if self.model.posterior is not None:
            posterior = self.model.posterior(motion, step_lengths)
            z = posterior.sample(torch.randn_like(posterior.mean)) if self.training else posterior.mean
            encoding = self.model.with_latent(sentence, z)
            kl = posterior.kl_to(self.model.latent_prior(sentence.context)).sum() / frame_lengths.sum().clamp(min=1)
        sequential = self.training and self.scheduled_sampling > 0 and self.scheduled_sampling_mode == "sequential"
        if sequential:
            params = self._sequential_sampling(encoding, motion, step_lengths)
        else:
            inputs = self._scheduled_inputs(encoding, motion, step_lengths) if self.training else None
            params = self.model.decode(encoding, motion, inputs, step_lengths)
        duration_loss = None
        if self.model.duration is not None:
            log_length = frame_lengths.clamp(min=1).to(encoding.context.dtype).log()
            duration_loss = ((self.model.predict_log_length(sentence.context) - log_length) ** 2).mean()
        t = torch.arange(steps + 1, device=targets.device)[None, :]
        flag_mask = t <= step_lengths[:, None]
        if cfg.reduction == 1:
            joint_mask = t < step_lengths[:, None]
        else:
            joint_mask = frame_joint_mask(frame_lengths, steps + 1, cfg.reduction, cfg.joints)
        # beta-NLL in training only: validation keeps the paper's loss, by which checkpoints are chosen
        beta = self.beta_nll if self.training else 0.0
        joint_loss, flag_loss = mdn_loss(params, targets, joint_mask, flag_mask, self.loss_kind, cfg.reduction, beta)
        return joint_loss, flag_loss, duration_loss, kl

    def _sequential_sampling(
        self, encoding: SentenceEncoding, motion: torch.Tensor, step_lengths: torch.Tensor
    ) -> MixtureParams:
        """The decoder run step by step over [B, T, G] steps: each next input is, with probability
        ``scheduled_sampling``, a sample (no gradient) of the decoder's own output, else the recorded
        step (flags always the recorded ones). :return: MixtureParams with leading [B, T + 1]."""
        model, decoder = self.model, self.model.decoder
        b, steps, _ = motion.shape
        total = step_lengths if model.duration is not None else None
        state = decoder.initial_state(encoding.context, total, encoding.memory)
        step_input = model.start_frames(b, motion.device)
        outputs = []
        for t in range(steps + 1):
            params, state = decoder.step(step_input, state)
            outputs.append(params)
            if t == steps:
                break
            with torch.no_grad():
                own = _sample_once(params.unsqueeze(1), 1)[:, 0]  # [B, G-1]
            replace = torch.rand(b, 1, device=motion.device) < self.scheduled_sampling
            joints = torch.where(replace, own, motion[:, t, :-1])
            step_input = torch.cat([joints, motion[:, t, -1:]], dim=-1)
        stack = lambda name: torch.stack([getattr(o, name) for o in outputs], dim=1)  # noqa: E731
        return MixtureParams(stack("log_weights"), stack("means"), stack("scales"), stack("active_logit"))

    def _scheduled_inputs(
        self, encoding: SentenceEncoding, motion: torch.Tensor, step_lengths: torch.Tensor
    ) -> torch.Tensor | None:
        """Teacher-forced inputs [B, T+1, G] with a share of the previous steps replaced by samples of
        the model's own (teacher-forced, no-gradient) prediction for them, from the same context
        [B, C]; flags stay the true ones."""
        if self.scheduled_sampling == 0:
            return None
        inputs = self.model.teacher_inputs(motion)
        with torch.no_grad():
            params = self.model.decode(encoding, motion, None, step_lengths)  # [B, T+1]: output t predicts input t+1
            b, steps = motion.shape[:2]
            predicted = _sample_once(params, steps)  # [B, T, G-1] joints for inputs 1..T
        replace = torch.rand(b, steps, 1, device=motion.device) < self.scheduled_sampling
        t = torch.arange(steps, device=motion.device)[None, :, None]
        replace &= t < step_lengths[:, None, None]
        joints = torch.where(replace, predicted, inputs[:, 1:, :-1])
        return torch.cat([inputs[:, :1], torch.cat([joints, inputs[:, 1:, -1:]], dim=-1)], dim=1)

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        joint_loss, flag_loss, duration_loss, kl = self._losses(batch)
        loss = joint_loss + flag_loss + (duration_loss if duration_loss is not None else 0.0)
        if kl is not None:
            loss = loss + self.kl_weight * kl
        self._check_finite(loss, batch_idx, batch.motion_ids)
        n = len(batch)
        self.log("train/loss", loss, prog_bar=True, batch_size=n, on_step=True, on_epoch=True, sync_dist=True)
        self.log("train/joint_loss", joint_loss, batch_size=n, on_epoch=True, sync_dist=True)
        self.log("train/flag_loss", flag_loss, batch_size=n, on_epoch=True, sync_dist=True)
        if duration_loss is not None:
            self.log("train/duration_loss", duration_loss, batch_size=n, on_epoch=True, sync_dist=True)
        if kl is not None:
            self.log("train/kl", kl, batch_size=n, on_epoch=True, sync_dist=True)
        return loss

    def _roundtrip_due(self) -> bool:
        return self._describer is not None and self.epoch_due(self.roundtrip_every)

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx != 0:
            return  # the motions view serves motion to language
        joint_loss, flag_loss, duration_loss, kl = self._losses(batch)
        n = len(batch)
        if duration_loss is not None:
            self.val_duration_loss.update(duration_loss, weight=n)
        frames = batch.motion_lengths.to(joint_loss).sum()
        if kl is not None:
            self.val_kl.update(kl, weight=frames)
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
            kl = self.val_kl.compute() if self.val_kl.update_called else 0.0  # the evidence bound's other half
            self.log("val/loss", joint + flag + kl, prog_bar=True, sync_dist=True)
            self.log("val/joint_loss", joint, sync_dist=True)
            self.log("val/flag_loss", flag, sync_dist=True)
            self.val_joint_loss.reset()
            self.val_flag_loss.reset()
        if self.val_duration_loss.update_called:
            self.log("val/duration_loss", self.val_duration_loss.compute(), sync_dist=True)
            self.val_duration_loss.reset()
        if self.val_kl.update_called:
            self.log("val/kl", self.val_kl.compute(), sync_dist=True)
            self.val_kl.reset()
        if not self.rt_bleu.updated:
            return
        for k, value in enumerate(self.rt_bleu.compute(), start=1):  # summed counts: the same on every rank
            self.log(f"val/rt_bleu_rank{k}", value, prog_bar=k == 1, sync_dist=True)
        self.rt_bleu.reset()

    # -- inference ----------------------------------------------------------------------------------
    def configure_generation(self, **overrides: Any) -> None:
        """Change the generation settings (None values leave a setting as it is).

        :raises ValueError: naming a key this model's generation does not have.
        """
        given = {k: v for k, v in overrides.items() if v is not None}
        unknown = sorted(set(given) - set(self.generation))
        if unknown:
            raise ValueError(f"unknown generation setting(s) for the mixture-density model: {', '.join(unknown)}")
        self.generation.update(given)

    def generate(self, words: torch.Tensor, word_lengths: torch.Tensor, **overrides: Any) -> SampledBeamResult:
        """W ranked motions per sentence (z-scored, 10 Hz), in eval mode."""
        settings = {**self.generation, **{k: v for k, v in overrides.items() if v is not None}}
        was_training = self.model.training
        self.model.eval()
        try:
            return beam_generate(self.model, words, word_lengths, **settings)
        finally:
            self.model.train(was_training)


def _sample_once(params: MixtureParams, steps: int) -> torch.Tensor:
    """One joint sample of each of the first ``steps`` outputs: [B, steps, J] (torch's RNG)."""
    first = params.first_steps(steps)
    b, _, k, j = first.means.shape
    flat = MixtureParams(first.log_weights.reshape(b * steps, k), first.means.reshape(b * steps, k, j),
                         first.scales.reshape(b * steps, k, j), first.active_logit.reshape(b * steps))  # fmt: skip
    noise = torch.cat([torch.rand(b * steps, 1, 2, device=flat.means.device),
                       torch.randn(b * steps, 1, j, device=flat.means.device)], dim=-1)  # fmt: skip
    return sample_frames(flat, noise)[:, 0, :-1].reshape(b, steps, j)


def check_judge(layout: MotionLayout, judge_layout: MotionLayout) -> None:
    """:raises ValueError: when a judge with ``judge_layout`` reads columns that a generator with
    ``layout`` does not write (a root block, other joints)."""
    if judge_layout.joints != layout.joints:
        raise ValueError("the round trip's motion-to-language checkpoint reads other joints than this model writes")
    if judge_layout.has_root and not layout.has_root:
        raise ValueError("the round trip's motion-to-language checkpoint was trained with data.root_features=true, "
                         "this language-to-motion model without: train both the same way")  # fmt: skip


def judge_input(
    frames: torch.Tensor, layout: MotionLayout, norm: NormStats, judge_layout: MotionLayout, judge_norm: NormStats
) -> torch.Tensor:
    """Generated frames [N, T, F+1] (z-scores under ``norm`` + flag) as the round trip's judge reads
    them: [N, T, F'+1] under ``judge_norm``. A root block the judge does not read is dropped.

    :raises ValueError: when the judge reads columns that the generator does not write (a root block,
        other joints).
    """
    check_judge(layout, judge_layout)
    if layout.has_root and not judge_layout.has_root:
        keep = len(layout.joints)
        frames = torch.cat([frames[..., :keep], frames[..., -1:]], dim=-1)
        norm = NormStats(norm.mean[:keep], norm.std[:keep])
    return _renormalise(frames, norm, judge_norm)


def _renormalise(frames: torch.Tensor, source: NormStats, target: NormStats) -> torch.Tensor:
    """Z-scores under ``source`` statistics -> z-scores under ``target`` (flag column unchanged)."""
    if source.mean.tolist() == target.mean.tolist() and source.std.tolist() == target.std.tolist():
        return frames
    radians = source.denormalize(frames[..., :-1])
    mean = torch.as_tensor(target.mean, device=frames.device)
    std = torch.as_tensor(target.std, device=frames.device)
    active = frames[..., -1:]
    return torch.cat([((radians - mean) / std) * active, active], dim=-1)
