import json
from pathlib import Path

import lightning as L
import pytest
from PIL import Image

from m2l_l2m.analysis.trajectories import plot_trajectories
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.lit.callbacks import GeneratedMotionPlots, MetricHistory
from m2l_l2m.lit.l2m_module import L2MModule
from m2l_l2m.lit.m2l_module import M2LModule

SMALL_M2L = {"encoder_units": 8, "decoder_units": 16, "embedding_size": 8}
SMALL_L2M = {"encoder_units": 8, "decoder_units": 16, "decoder_layers": 1, "embedding_size": 8, "components": 2}


@pytest.fixture
def dm(tiny_release: Path) -> MotionLanguageDataModule:
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=8,
                                      train_offsets=[0])  # fmt: skip
    module.setup()
    return module


def _trainer(tmp_path: Path, callbacks: list, **kwargs) -> L.Trainer:
    return L.Trainer(logger=False, enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                     default_root_dir=tmp_path, limit_train_batches=2, limit_val_batches=1, num_sanity_val_steps=1,
                     callbacks=callbacks, **kwargs)  # fmt: skip


def test_history_records_validation_only_in_epochs_that_validated(dm, tmp_path: Path):
    history = MetricHistory(dirpath=str(tmp_path))
    module = M2LModule(dm.checkpoint_state(), net=SMALL_M2L, decoding={"width": 2, "max_length": 4})
    _trainer(tmp_path, [history], max_epochs=3, check_val_every_n_epoch=2).fit(module, datamodule=dm)
    written = json.loads((tmp_path / "history.json").read_text())["epochs"]
    assert [r["epoch"] for r in written] == [0, 1, 2]
    has_val = [any(k.startswith("val/") for k in r["metrics"]) for r in written]
    assert has_val == [False, True, False]  # the sanity check and stale values are not recorded
    assert all("train/loss_epoch" in r["metrics"] and not any(k.endswith("_step") for k in r["metrics"])
               for r in written)  # fmt: skip
    assert (tmp_path / "curves.png").stat().st_size > 1000
    restored = MetricHistory()
    restored.load_state_dict(history.state_dict())
    assert restored.epochs == written


def test_generated_motion_plots_for_language_to_motion_only(dm, tmp_path: Path):
    plots = GeneratedMotionPlots(every_n_epochs=1, sentences=2, dirpath=str(tmp_path))
    module = L2MModule(dm.checkpoint_state(), net=SMALL_L2M, generation={"width": 3, "samples": 2, "max_length": 5})
    _trainer(tmp_path, [plots], max_epochs=1).fit(module, datamodule=dm)
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "filmstrip_epoch000_0.png", "filmstrip_epoch000_1.png",
        "trajectories_epoch000_0.png", "trajectories_epoch000_1.png",
    ]  # fmt: skip
    with Image.open(tmp_path / "plots" / "filmstrip_epoch000_0.png") as strip:
        assert strip.size == (1920, 510)  # 8 poses of the generated and the recorded motion
    m2l_dir = tmp_path / "m2l"
    m2l = M2LModule(dm.checkpoint_state(), net=SMALL_M2L, decoding={"width": 2, "max_length": 4})
    plots = GeneratedMotionPlots(every_n_epochs=1, dirpath=str(m2l_dir))
    _trainer(m2l_dir, [plots], max_epochs=1).fit(m2l, datamodule=dm)
    assert not (m2l_dir / "plots").exists()


def test_a_picture_that_fails_does_not_end_the_run(dm, tmp_path: Path, monkeypatch, caplog):
    def broken(*args, **kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr("m2l_l2m.lit.callbacks.plot_curves", broken)
    module = M2LModule(dm.checkpoint_state(), net=SMALL_M2L, decoding={"width": 2, "max_length": 4})
    trainer = _trainer(tmp_path, [MetricHistory(dirpath=str(tmp_path))], max_epochs=1)
    trainer.fit(module, datamodule=dm)
    assert trainer.state.finished and (tmp_path / "history.json").is_file()
    assert "training curves skipped: RuntimeError: no display" in caplog.text


def test_trajectory_plot_takes_suffixed_joint_names_and_refuses_unknown_joints(tmp_path: Path):
    import numpy as np

    names = ["LKx_joint", "RKx_joint", "BTx_joint"]
    motions = [np.zeros((5, 3)), np.ones((3, 3))]
    path = plot_trajectories(motions, names, tmp_path / "t.png", reference=np.zeros((4, 3)), title="walk")
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError, match="none of the joints"):
        plot_trajectories(motions, ["a", "b", "c"], tmp_path / "u.png")


def test_history_leaves_out_values_of_earlier_epochs(dm, tmp_path: Path):
    history = MetricHistory(dirpath=str(tmp_path))
    module = M2LModule(dm.checkpoint_state(), net=SMALL_M2L, decoding={"width": 2, "max_length": 4},
                       bleu_every_n_epochs=2)  # fmt: skip
    _trainer(tmp_path, [history], max_epochs=4).fit(module, datamodule=dm)
    has_bleu = ["val/bleu_rank1" in r["metrics"] for r in history.epochs]
    assert has_bleu == [False, True, False, True]  # epoch 3 did not decode: its callback_metrics were stale
    assert all("val/loss" in r["metrics"] for r in history.epochs)


def test_drawing_generated_motions_leaves_the_random_stream_alone(dm, tmp_path: Path):
    import torch

    module = L2MModule(dm.checkpoint_state(), net=SMALL_L2M, generation={"width": 2, "samples": 2, "max_length": 4})
    trainer = _trainer(tmp_path, [], max_epochs=1)
    trainer.fit(module, datamodule=dm)
    torch.manual_seed(7)
    expected = torch.rand(3)
    torch.manual_seed(7)
    GeneratedMotionPlots(every_n_epochs=1, dirpath=str(tmp_path / "p")).on_validation_epoch_end(trainer, module)
    assert len(list((tmp_path / "p" / "plots").glob("trajectories_*.png"))) == 2  # it drew (and iterated a DataLoader)
    assert torch.equal(torch.rand(3), expected)


def test_generated_motion_plots_follow_the_round_trip_schedule_by_default():
    from types import SimpleNamespace

    asked = []
    module = SimpleNamespace(task="l2m", roundtrip_every=5, epoch_due=lambda every: asked.append(every) or False)
    trainer = SimpleNamespace(is_global_zero=True)
    GeneratedMotionPlots().on_validation_epoch_end(trainer, module)
    GeneratedMotionPlots(every_n_epochs=2).on_validation_epoch_end(trainer, module)
    assert asked == [5, 2]
