"""A checkpoint chosen by the validation round trip falls back to val/loss when there is none."""

from omegaconf import OmegaConf

from m2l_l2m.cli.train import fall_back_without_round_trip


def _cfg(monitor: str, m2l_ckpt: str | None):
    return OmegaConf.create({"callbacks": {"model_checkpoint": {"monitor": monitor, "mode": "max"}},
                             "roundtrip": {"m2l_ckpt": m2l_ckpt}})  # fmt: skip


def test_round_trip_monitor_without_a_describer_follows_val_loss(caplog):
    cfg = _cfg("val/rt_bleu_rank1", None)
    fall_back_without_round_trip(cfg)
    assert cfg.callbacks.model_checkpoint.monitor == "val/loss" and cfg.callbacks.model_checkpoint.mode == "min"
    assert "needs roundtrip.m2l_ckpt" in caplog.text


def test_round_trip_monitor_with_a_describer_and_other_monitors_are_kept():
    cfg = _cfg("val/rt_bleu_rank1", "some/m2l/run")
    fall_back_without_round_trip(cfg)
    assert cfg.callbacks.model_checkpoint.monitor == "val/rt_bleu_rank1"
    other = _cfg("val/bleu_rank1", None)
    fall_back_without_round_trip(other)
    assert other.callbacks.model_checkpoint.monitor == "val/bleu_rank1"
    fall_back_without_round_trip(OmegaConf.create({"callbacks": None}))  # no callbacks: nothing to do
