"""``model.optim.schedule``: a constant learning rate by default, a cosine decay to 0 over the run's
training steps with ``cosine``, and a clear error for anything else."""

import lightning as L
import pytest


def _module(tiny_release, **optim):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.lit.tokenizer_module import TokenizerModule

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=4)
    dm.setup()
    net = {"codes": 8, "code_size": 4, "width": 8}
    return TokenizerModule(dm.checkpoint_state(), net=net, optim={"lr": 0.01, **optim}), dm


def _learning_rates(module, dm, epochs: int = 2) -> tuple[float, list[float]]:
    """The learning rate before each training step and after the run."""
    seen: list[float] = []

    class Record(L.Callback):
        def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
            seen.append(trainer.optimizers[0].param_groups[0]["lr"])

    trainer = L.Trainer(max_epochs=epochs, limit_train_batches=3, limit_val_batches=0, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                        callbacks=[Record()])  # fmt: skip
    trainer.fit(module, datamodule=dm)
    return trainer.optimizers[0].param_groups[0]["lr"], seen


def test_the_learning_rate_stays_constant_without_a_schedule(tiny_release):
    module, dm = _module(tiny_release)
    final, seen = _learning_rates(module, dm)
    assert seen == [0.01] * 6 and final == 0.01


def test_a_cosine_schedule_falls_to_zero_over_the_run(tiny_release):
    module, dm = _module(tiny_release, schedule="cosine")
    final, seen = _learning_rates(module, dm)
    assert len(seen) == 6 and seen[0] == pytest.approx(0.01)
    assert all(a > b for a, b in zip(seen, seen[1:]))  # stepped every batch, across the epoch boundary
    assert seen[3] == pytest.approx(0.005)  # half a cosine: 0.01 * (1 + cos(pi * 3 / 6)) / 2 at step 3
    assert final == pytest.approx(0.0, abs=1e-12)


def test_an_unknown_schedule_is_refused(tiny_release):
    from m2l_l2m.errors import ConfigError

    with pytest.raises(ConfigError, match=r"model.optim.schedule must be one of \(None, 'cosine'\), got 'linear'"):
        _module(tiny_release, schedule="linear")
