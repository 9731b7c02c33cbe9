"""What both directions' LightningModules share: data state, NAdam, epoch schedules, checkpoint tag."""

from __future__ import annotations

from typing import Any

import lightning as L
import torch
from lightning.pytorch.trainer.states import TrainerFn

from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import MotionLayout
from m2l_l2m.data.text import Vocabulary
from m2l_l2m.errors import ConfigError

CHECKPOINT_KEY = "m2l_l2m"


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
        self.norm = NormStats.from_dict(data_state["norm"])
        self.layout = MotionLayout.of(data_state)
        self.motion_features = self.layout.width + 1
        self.optim = {"lr": 1e-3, "betas": (0.9, 0.999), "weight_decay": 0.0, **(optim or {})}
        for key, positive in (("lr", True), ("weight_decay", False)):
            value = self.optim[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0 or (positive and not value):
                wanted = "a positive number" if positive else "a number >= 0"
                raise ConfigError(f"model.optim.{key} must be {wanted}, got {value!r}")
        self.logged_names: set[str] = set()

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

    def configure_optimizers(self) -> torch.optim.Optimizer:
        """NAdam (Adam with Nesterov momentum), as the paper."""
        o = self.optim
        return torch.optim.NAdam(self.parameters(), lr=o["lr"], betas=tuple(o["betas"]), weight_decay=o["weight_decay"])

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        checkpoint[CHECKPOINT_KEY] = {"task": self.task, "vocab_size": len(self.vocab)}
