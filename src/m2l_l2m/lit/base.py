"""What both directions' LightningModules share: data state, NAdam, epoch schedules, checkpoint tag."""

from __future__ import annotations

from typing import Any

import lightning as L
import torch
from lightning.pytorch.trainer.states import TrainerFn

from m2l_l2m.data.lexicon import LexiconVocabulary, lexicon_vocabulary
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout
from m2l_l2m.data.text import Vocabulary
from m2l_l2m.data.word_vectors import input_vocabulary, load_word_vectors, vector_table
from m2l_l2m.errors import ConfigError
from m2l_l2m.models.word_embedding import WordTable

CHECKPOINT_KEY = "m2l_l2m"
SCHEDULES = (None, "cosine")
"""``model.optim.schedule``: a constant learning rate (None) or a cosine decay to 0 over the run."""


class SequenceModule(L.LightningModule):
    """Base of :class:`~m2l_l2m.lit.m2l_module.M2LModule` and :class:`~m2l_l2m.lit.l2m_module.L2MModule`.

    Subclasses set ``task`` and call :meth:`_init_common` from ``__init__``.
    """

    task = ""

    def _store_settings(self, name: str, settings: Any) -> None:
        """Keep decoding ``settings`` (a :class:`~m2l_l2m.decoding.config.CheckedConfig`) as
        ``<name>_config`` and in the checkpoint's hyperparameters under ``name``."""
        setattr(self, f"{name}_config", settings)
        self.hparams[name] = settings.to_dict()

    def _init_common(self, data_state: dict[str, Any], optim: dict[str, Any] | None) -> None:
        self.vocab = Vocabulary(data_state["vocab"])
        self.trained_words = len(self.vocab)  # the input vocabulary's training words (all, without word vectors)
        self.norm = NormStats.from_dict(data_state["norm"])
        self.layout = MotionLayout.of(data_state)
        self.motion_features = self.layout.width + 1
        self.optim = {"lr": 1e-3, "betas": (0.9, 0.999), "weight_decay": 0.0, "schedule": None, **(optim or {})}
        if self.optim["schedule"] not in SCHEDULES:
            raise ConfigError(f"model.optim.schedule must be one of {SCHEDULES}, got {self.optim['schedule']!r}")
        for key, positive in (("lr", True), ("weight_decay", False)):
            value = self.optim[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0 or (positive and not value):
                wanted = "a positive number" if positive else "a number >= 0"
                raise ConfigError(f"model.optim.{key} must be {wanted}, got {value!r}")
        self.logged_names: set[str] = set()

    def _input_words(self, net: dict[str, Any] | None) -> WordTable | None:
        """With ``model.net.word_vectors``: extend :attr:`vocab` by the vectors' words (the training
        words' ids unchanged, :func:`~m2l_l2m.data.word_vectors.input_vocabulary`) and return every
        input id's pretrained vector for the sentence encoder; None (the vocabulary as it is) without."""
        return self._word_table(net, extend=True)

    def _word_table(self, net: dict[str, Any] | None, extend: bool) -> WordTable | None:
        """With ``model.net.word_vectors``: the pretrained vector of every id of :attr:`vocab`, which
        ``extend`` first extends by the vectors' words (a sentence encoder's input; a describer, which
        writes the training words, keeps its vocabulary); None without."""
        name = (net or {}).get("word_vectors")
        if name is None:
            return None
        vectors = load_word_vectors(str(name), (net or {}).get("word_vectors_limit", 200_000))
        if extend:
            self.vocab = input_vocabulary(self.vocab, vectors)
        table, found = vector_table(self.vocab, vectors)
        return WordTable(torch.from_numpy(table), torch.from_numpy(found), self.trained_words)

    def use_word_lexicon(self, name: str | None) -> None:
        """Read the words outside the training words through the lexicon ``name``
        (``model.word_lexicon``, :mod:`~m2l_l2m.data.lexicon`) from now on; None or ``"none"``: as
        they are. Training sentences hold training words only, so a trained model may be given one
        afterwards."""
        plain = Vocabulary(self.vocab.words) if isinstance(self.vocab, LexiconVocabulary) else self.vocab
        off = name is None or name == "none"
        self.vocab = plain if off else lexicon_vocabulary(plain, self.trained_words, str(name))

    def lexicon_reading(self, tokens: list[str]) -> dict[str, str]:
        """The words of ``tokens`` read through the lexicon -> the training word each is read as."""
        if not isinstance(self.vocab, LexiconVocabulary):
            return {}
        read = {t: self.vocab.read_as(t) for t in dict.fromkeys(tokens)}
        return {t: r for t, r in read.items() if r != t}

    def word_reading(self, tokens: list[str]) -> tuple[list[str], list[str]]:
        """How this module reads a sentence's ``tokens``: (the words read by their pretrained vector
        only, never in training; the words it cannot read at all, encoded as UNK), each once, in order."""
        through_lexicon = self.lexicon_reading(tokens)
        words = [w for w in dict.fromkeys(tokens) if w not in through_lexicon]
        unknown = [w for w in words if w not in self.vocab]
        return [w for w in words if w in self.vocab and self.vocab.index[w] >= self.trained_words], unknown

    def log(self, name: str, value: Any, *args: Any, **kwargs: Any) -> None:
        """``LightningModule.log`` that remembers the names logged, so that a per-epoch record
        (:class:`~m2l_l2m.lit.callbacks.MetricHistory`) can leave out values of earlier epochs that
        ``trainer.callback_metrics`` still holds (BLEU logged every N epochs)."""
        self.logged_names.add(name)
        super().log(name, value, *args, **kwargs)

    def _check_finite(self, loss: torch.Tensor, batch_idx: int, motion_ids: list[str]) -> None:
        """Stop on a non-finite loss, naming where, before a broken checkpoint is written."""
        if not torch.isfinite(loss):
            more = ", ..." if len(motion_ids) > 5 else ""
            raise FloatingPointError(
                f"non-finite training loss ({loss.item()}) at epoch {self.current_epoch}, batch {batch_idx} "
                f"(motions {', '.join(motion_ids[:5])}{more}); stopping before a broken checkpoint is written"
            )

    def epoch_due(self, every_n_epochs: int) -> bool:
        """True in every N-th epoch and in the last one (never in the sanity check); always in
        ``trainer.validate``."""
        if self.trainer.sanity_checking:
            return False
        if self.trainer.state.fn != TrainerFn.FITTING:
            return True
        epoch = self.current_epoch + 1
        last = self.trainer.max_epochs is not None and epoch >= self.trainer.max_epochs
        return epoch % max(1, every_n_epochs) == 0 or last

    def configure_optimizers(self) -> torch.optim.Optimizer | dict[str, Any]:
        """NAdam (Adam with Nesterov momentum), as the paper; with ``model.optim.schedule=cosine``
        its learning rate falls from ``lr`` to 0 along a half cosine over the run's training steps
        (``trainer.max_epochs``), stepped every batch."""
        o = self.optim
        optimizer = torch.optim.NAdam(
            self.parameters(), lr=o["lr"], betas=tuple(o["betas"]), weight_decay=o["weight_decay"]
        )
        if o["schedule"] is None:
            return optimizer
        steps = max(int(self.trainer.estimated_stepping_batches), 1)
        scheduler = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=steps)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "step"}}

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        checkpoint[CHECKPOINT_KEY] = {"task": self.task, "vocab_size": len(self.vocab)}
