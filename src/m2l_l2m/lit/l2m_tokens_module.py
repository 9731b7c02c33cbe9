"""The LightningModule of language to motion over motion tokens: token cross entropy, validation
round trip; motions come out of the frozen tokenizer's decoder."""

from __future__ import annotations

from collections import Counter
from typing import Any

import torch
from torchmetrics import MeanMetric

from m2l_l2m.checkpoints import resolve_checkpoint_path
from m2l_l2m.data.clauses import split_clauses
from m2l_l2m.data.datasets import MotionLanguageBatch
from m2l_l2m.data.text import count_lexicon
from m2l_l2m.decoding.config import TokenGenerationConfig
from m2l_l2m.decoding.consensus import by_consensus
from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult
from m2l_l2m.decoding.step_composition import compose_steps, sentence_clauses, with_rows
from m2l_l2m.decoding.token_generate import amplitude_draws, search_tokens
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.base import SequenceModule
from m2l_l2m.lit.l2m_module import RoundTripMixin, check_readable, load_roundtrip_describer
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.models.l2m_tokens import (
    CODE_OFFSET,
    TokenL2MConfig,
    TokenLanguageToMotion,
    code_sequences,
    tokens_to_codes,
)
from m2l_l2m.models.parameters import parameter_count
from m2l_l2m.models.phases import action_cycles, action_span, motion_period, pace_loss, rest_shares, span_in_steps
from m2l_l2m.models.retired import RETIRED_IN, drop_retired
from m2l_l2m.models.tokenizer import MotionTokenizer, TokenizerConfig, Tokens, with_active_flag
from m2l_l2m.models.word_loss import masked_cross_entropy

RETIRED_GENERATION_OPTIONS = {"repeat_grace": 0, "guidance": 0.0}
"""``model.generation`` settings measured without a gain (docs/models.md, "Retired options"), with
the value at which each did nothing: what older checkpoints hold."""


def load_tokenizer(path: str) -> tuple[dict[str, Any], dict[str, torch.Tensor], dict[str, Any]]:
    """(sizes, weights, data state) of a tokenizer checkpoint or run folder.

    :raises ValueError: when ``path`` is not a tokenizer checkpoint (naming what it is).
    """
    from m2l_l2m.lit.loading import load_module  # here: loading imports this module

    module = load_module(resolve_checkpoint_path(path), "tokenizer")
    return module.model.cfg.to_dict(), module.model.state_dict(), module.hparams.data_state


class L2MTokensModule(RoundTripMixin, SequenceModule):
    """Trains :class:`TokenLanguageToMotion` on the codes a frozen tokenizer gives each recorded
    motion; generated tokens become frames through the tokenizer's decoder. The tokenizer's weights
    are part of this module's checkpoint, which needs nothing else to generate.

    :param tokenizer_ckpt: a tokenizer checkpoint or run folder (trained on the same corpus, with
        the same motion columns); None when loading a checkpoint of this module.
    :param tokenizer_net: the tokenizer's sizes (filled in from ``tokenizer_ckpt``).
    :param generation: :class:`~m2l_l2m.decoding.config.TokenGenerationConfig`'s fields.
    :param token_noise: share of the teacher-forced input tokens replaced by random codes in
        training (T2M-GPT's corruption against exposure bias; 0: none).
    :param head_weight: weight of the heads' squared errors (the posture's, mean over features,
        with a tokenizer that has a posture; the log count of codes') beside the tokens' cross entropy.
    :param word_lexicon: ``wordnet``: a word outside the training words is read as the training
        word WordNet puts nearest (:mod:`~m2l_l2m.data.lexicon`); None: as it is.
    """

    task = "l2m_tokens"

    def __init__(
        self,
        data_state: dict[str, Any],
        tokenizer_ckpt: str | None = None,
        tokenizer_net: dict[str, Any] | None = None,
        net: dict[str, Any] | None = None,
        optim: dict[str, Any] | None = None,
        generation: dict[str, Any] | None = None,
        token_noise: float = 0.0,
        head_weight: float = 1.0,
        roundtrip_m2l_ckpt: str | None = None,
        roundtrip_every_n_epochs: int = 1,
        roundtrip_max_sentences: int | None = 64,
        word_lexicon: str | None = None,
    ) -> None:
        super().__init__()
        if not 0.0 <= token_noise < 1.0:
            raise ConfigError(f"model.token_noise must be in [0, 1), got {token_noise}")
        weights = None
        if tokenizer_ckpt:
            tokenizer_net, weights, tokenizer_data = load_tokenizer(tokenizer_ckpt)
            _check_same_motions(data_state, tokenizer_data, tokenizer_ckpt)
        if tokenizer_net is None:
            raise ConfigError("the token model needs model.tokenizer_ckpt: a tokenizer checkpoint or run folder")
        given = drop_retired(dict(generation or {}), RETIRED_GENERATION_OPTIONS, "model.generation.", RETIRED_IN)
        self.generation_config = TokenGenerationConfig.from_dict(given)  # refused here, not epochs later
        self.save_hyperparameters(ignore=["tokenizer_ckpt"])
        self.hparams["tokenizer_net"] = tokenizer_net
        self._store_settings("generation", self.generation_config)
        self._init_common(data_state, optim)
        self.tokenizer = MotionTokenizer(TokenizerConfig.from_options(**tokenizer_net))
        if weights is not None:
            self.tokenizer.load_state_dict(weights)
        self.tokenizer.requires_grad_(False)
        posture = self.tokenizer.statistics_width  # the posture head also writes the log spread with one
        words = self._input_words(net)
        self.use_word_lexicon(word_lexicon)
        cfg = TokenL2MConfig.from_options(vocab_size=len(self.vocab), codes=self.tokenizer.cfg.codes,
                                          posture_features=posture, **(net or {}))  # fmt: skip
        self.model = TokenLanguageToMotion(cfg, count_lexicon(self.vocab) if cfg.count_input else None, words)
        self.token_noise, self.head_weight = token_noise, head_weight
        self.roundtrip_every, self.roundtrip_max = roundtrip_every_n_epochs, roundtrip_max_sentences
        self.rt_bleu = RankedBleu(self.generation_config.width)
        # means over every target token (and motion) of the split, however it is cut into batches
        self.val_token_loss, self.val_head_loss = MeanMetric(), MeanMetric()
        self._describer = None
        if roundtrip_m2l_ckpt:
            object.__setattr__(self, "_describer", load_roundtrip_describer(roundtrip_m2l_ckpt))
            check_readable(self.layout, self._describer.layout)
        self._rt_seen = 0
        # the words that open a clause in the training sentences (checkpoints before them: none)
        self.clause_openers = frozenset(data_state.get("clause_openers", ()))

    def clauses(self, tokens: list[str]) -> list[list[str]]:
        """The clauses this model writes a motion of each for a tokenised sentence (one, the
        sentence, unless ``generation.steps=clauses`` cuts it: :func:`~m2l_l2m.data.clauses.split_clauses`)."""
        if self.generation_config.steps != "clauses":
            return [list(tokens)]
        return split_clauses(tokens, self.clause_openers)

    def adopt_clause_openers(self, data_state: dict[str, Any]) -> None:
        """Take the clause openers of ``data_state`` (a DataModule's ``checkpoint_state()`` of this
        model's corpus) where this checkpoint was written before they were kept."""
        if not self.clause_openers:
            self.clause_openers = frozenset(data_state.get("clause_openers", ()))

    @property
    def generation(self) -> dict[str, Any]:
        """The generation settings as a dict (as the mixture-density module's ``generation``)."""
        return self.generation_config.to_dict()

    def configure_generation(self, **overrides: Any) -> None:
        """Change the generation settings (None values leave a setting as it is), validated.

        :raises ValueError: naming an unknown key or a bad value.
        """
        self._store_settings("generation", self.generation_config.replace(**overrides))

    def train(self, mode: bool = True) -> L2MTokensModule:
        """Train mode for the token model; the tokenizer always stays in eval mode (its codebook's
        EMA updates happen in training mode only)."""
        super().train(mode)
        self.tokenizer.eval()
        return self

    def parameter_report(self) -> dict[str, int]:
        count = parameter_count
        return {"encoder": count(self.model.encoder), "decoder": count(self.model.decoder),
                "tokenizer (frozen)": count(self.tokenizer)}  # fmt: skip

    # -- steps --------------------------------------------------------------------------------------
    def _losses(self, batch: MotionLanguageBatch) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor]:
        """(mean cross entropy per target token, the heads' loss or None, the number of target
        tokens) of a batch, teacher-forced on the tokens of its recorded motions. The heads' loss is
        the posture's mean squared error (z units; with the tokenizer's spread, over the posture and
        the log spread) plus that of the log count of codes (and, with
        the span input, that of the shares of the codes at rest before and after the action; with
        the pace input, :func:`~m2l_l2m.models.phases.pace_loss`)."""
        target = self.tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths.to(batch.motion.device))
        tokens, lengths = code_sequences(target.codes, target.counts)
        inputs = tokens[:, :-1]
        if self.training and self.token_noise > 0:
            random = torch.randint_like(inputs, CODE_OFFSET, self.model.cfg.token_vocab_size)
            replace = (torch.rand(inputs.shape, device=inputs.device) < self.token_noise) & (inputs >= CODE_OFFSET)
            inputs = torch.where(replace, random, inputs)
        spans = cycles = period_codes = None
        if self.model.cfg.span_input:
            frames, lengths = batch.motion[..., :-1], batch.motion_lengths.to(batch.motion.device)
            stride, frame_span = self.tokenizer.cfg.stride, action_span(frames, lengths)
            spans = span_in_steps(frame_span, lengths, stride)  # within the codes' count
            if self.model.cfg.pace_input:
                period = motion_period(frames, lengths, frame_span)  # frames
                cycles, period_codes = action_cycles(period, spans, stride), period / stride
        out = self.model(batch.words, batch.word_lengths, inputs, target.counts, spans, cycles)
        heads = []
        if out.posture is not None:
            heads.append(((out.posture - self.tokenizer.statistics(target)) ** 2).mean())
        if out.log_count is not None:
            heads.append(((out.log_count - target.counts.clamp(min=1).to(out.log_count).log()) ** 2).mean())
        if out.rests is not None:
            heads.append(((out.rests - rest_shares(spans, target.counts)) ** 2).mean())
        if out.pace is not None:
            heads.append(pace_loss(out.pace, period_codes))
        head_loss = sum(heads) if heads else None
        return masked_cross_entropy(out.logits, tokens[:, 1:], lengths - 1), head_loss, (lengths - 1).sum()

    def training_step(self, batch: MotionLanguageBatch, batch_idx: int) -> torch.Tensor:
        token_loss, head_loss, _ = self._losses(batch)
        loss = token_loss if head_loss is None else token_loss + self.head_weight * head_loss
        self._check_finite(loss, batch_idx, batch.motion_ids)
        n = len(batch)
        self.log("train/loss", loss, prog_bar=True, batch_size=n, on_step=True, on_epoch=True, sync_dist=True)
        self.log("train/token_loss", token_loss, batch_size=n, on_epoch=True, sync_dist=True)
        if head_loss is not None:
            self.log("train/head_loss", head_loss, batch_size=n, on_epoch=True, sync_dist=True)
        return loss

    def _roundtrip_due(self) -> bool:
        return self._describer is not None and self.epoch_due(self.roundtrip_every)

    def validation_step(self, batch: MotionLanguageBatch, batch_idx: int, dataloader_idx: int = 0) -> None:
        if dataloader_idx != 0:
            return
        token_loss, head_loss, count = self._losses(batch)
        self.val_token_loss.update(token_loss, weight=count.to(token_loss))
        if head_loss is not None:
            self.val_head_loss.update(head_loss, weight=len(batch))
        if self._roundtrip_due() and (self.roundtrip_max is None or self._rt_seen < self.roundtrip_max):
            self._rt_seen += len(batch)
            ranked = self.roundtrip(batch.words, batch.word_lengths)
            self.rt_bleu.update([[d.text for d in r] for r in ranked], batch.references)

    def on_validation_epoch_end(self) -> None:
        self._rt_seen = 0
        if self.val_token_loss.update_called:
            token = self.val_token_loss.compute()
            loss = token
            if self.val_head_loss.update_called:
                heads = self.val_head_loss.compute()
                loss = token + self.head_weight * heads
                self.log("val/head_loss", heads, sync_dist=True)
                self.val_head_loss.reset()
            self.log("val/loss", loss, prog_bar=True, sync_dist=True)
            self.log("val/token_loss", token, sync_dist=True)
            self.val_token_loss.reset()
        if not self.rt_bleu.updated:
            return
        for k, value in enumerate(self.rt_bleu.compute(), start=1):
            self.log(f"val/rt_bleu_rank{k}", value, prog_bar=k == 1, sync_dist=True)
        self.rt_bleu.reset()

    # -- inference ----------------------------------------------------------------------------------
    def generate(self, words: torch.Tensor, word_lengths: torch.Tensor, **overrides: Any) -> SampledBeamResult:
        """W ranked motions per sentence: frames [B, W, T, F+1] (z-scored, 10 Hz, the active flag
        last), lengths [B, W] in frames, scores [B, W] (the token sequences' log probabilities).
        With ``steps=clauses`` a sentence of several steps is written a clause at a time
        (:mod:`~m2l_l2m.decoding.step_composition`)."""
        cfg = self.generation_config.replace(**overrides)
        result = self._generate(words, word_lengths, cfg)
        if cfg.steps != "clauses":
            return result
        (ids, lengths), owners = sentence_clauses(self.vocab, words, word_lengths, self.clause_openers)
        several = sorted(b for b, n in Counter(owners).items() if n > 1)
        if not several:
            return result
        # the sentences of one clause keep the rows (and so the draws) of the whole batch's search
        picked = [c for c, b in enumerate(owners) if b in several]
        ids, lengths = ids[picked], lengths[picked]
        rests = self._rest_shares(ids, lengths) if cfg.step_rests == "cut" else None
        joined = compose_steps(self._generate(ids, lengths, cfg), [several.index(owners[c]) for c in picked],
                               len(several), cfg.step_blend, rests, cfg.step_still, cfg.step_join,
                               cfg.step_hold, cfg.step_hold_speed)  # fmt: skip
        return with_rows(result, several, joined)

    def _rest_shares(self, words: torch.Tensor, word_lengths: torch.Tensor) -> torch.Tensor | None:
        """[B, 2] the rest head's shares of each sentence's motion at rest before and after its
        action (None without the head: ``net.span_input``)."""
        was_training = self.model.training
        self.model.eval()
        try:
            with torch.no_grad():
                return self.model.predict(self.model.initial_state(words, word_lengths)[1])[2]
        finally:
            self.model.train(was_training)

    def _generate(
        self, words: torch.Tensor, word_lengths: torch.Tensor, cfg: TokenGenerationConfig
    ) -> SampledBeamResult:
        was_training = self.model.training
        self.model.eval()
        drawn = cfg.replace(width=cfg.candidates) if cfg.candidates else cfg
        try:
            with torch.no_grad():
                result, posture = search_tokens(self.model, words, word_lengths, drawn)
        finally:
            self.model.train(was_training)
        b, w, steps = result.tokens.shape
        codes, counts = tokens_to_codes(result.tokens.reshape(b * w, steps), result.lengths.reshape(-1),
                                        result.finished.reshape(-1))  # fmt: skip
        if posture is not None:
            posture = posture.repeat_interleave(w, dim=0)
            if cfg.spread_draw > 0:
                posture = self.tokenizer.amplified(posture, amplitude_draws(b, w, cfg.spread_draw, cfg.seed))
        frames = self.decode_tokens(self.tokenizer.tokens_with(codes, counts, posture))
        generated = SampledBeamResult(
            frames=frames.reshape(b, w, *frames.shape[1:]),
            lengths=(counts * self.tokenizer.cfg.stride).reshape(b, w),
            scores=result.scores,
            finished=result.finished,
        )
        return by_consensus(generated, cfg.width) if cfg.rank == "consensus" else generated

    def decode_tokens(self, tokens: Tokens) -> torch.Tensor:
        """Z-scored frames [N, T, F+1] (the flag 1 at each code's frames, 0 after) of N motions' tokens."""
        return with_active_flag(self.tokenizer.decode(tokens), tokens.counts * self.tokenizer.cfg.stride)


def _check_same_motions(data_state: dict[str, Any], tokenizer_data: dict[str, Any], path: str) -> None:
    """:raises ValueError: when the tokenizer read other motion columns or other normalisation than
    this model's data (another corpus, or ``data.root_features`` set differently)."""
    for key, what in (
        ("joints", "joints"),
        ("root_features", "root block (data.root_features)"),
        ("norm", "normalisation"),
    ):
        if (data_state.get(key) or None) != (tokenizer_data.get(key) or None):
            raise ConfigError(f"the tokenizer {path} was trained with another {what} than this data: train both on "
                             "the same corpus with the same data.root_features")  # fmt: skip
