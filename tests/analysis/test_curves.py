from pathlib import Path

import pytest

from m2l_l2m.analysis.curves import _panels, plot_curves, read_history, series

HISTORY = [
    {"epoch": 0, "metrics": {"train/loss_epoch": 3.0, "val/loss": 3.2}},
    {"epoch": 1, "metrics": {"train/loss_epoch": 2.0}},  # no validation in this epoch
    {"epoch": 2, "metrics": {"train/loss_epoch": 1.5, "val/loss": 2.9, "val/bleu_rank2": 0.2, "val/bleu_rank1": 0.3}},
]


def test_series_skips_epochs_without_the_metric_and_counts_from_one():
    assert series(HISTORY, "val/loss") == ([1, 3], [3.2, 2.9])
    assert series(HISTORY, "train/loss_epoch") == ([1, 2, 3], [3.0, 2.0, 1.5])


def test_panels_group_losses_and_bleu_ranks_in_rank_order():
    keys = {k for r in HISTORY for k in r["metrics"]} | {"val/rt_bleu_rank10", "val/rt_bleu_rank2"}
    assert _panels(keys) == [
        ("loss", ["train/loss_epoch", "val/loss"]),
        ("validation BLEU", ["val/bleu_rank1", "val/bleu_rank2"]),
        ("round-trip BLEU", ["val/rt_bleu_rank2", "val/rt_bleu_rank10"]),
    ]


def test_plot_curves_writes_a_png(tmp_path: Path):
    assert plot_curves(HISTORY, tmp_path / "c.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="no epochs"):
        plot_curves([], tmp_path / "d.png")
    with pytest.raises(FileNotFoundError, match="no history.json"):
        read_history(tmp_path)
