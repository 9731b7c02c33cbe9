"""Training curves (the paper's figures 6 and 8): losses and BLEU against the epoch, from a run's history."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from m2l_l2m.analysis.figures import pyplot, save_figure
from m2l_l2m.errors import UsageError

HISTORY_FILE = "history.json"
CURVES_FILE = "curves.png"


def read_history(run_dir: str | Path) -> list[dict[str, Any]]:
    """The per-epoch records a run's :class:`~m2l_l2m.lit.callbacks.MetricHistory` wrote."""
    path = Path(run_dir) / HISTORY_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {HISTORY_FILE} in {run_dir}: is it an m2l-train run folder?")
    return json.loads(path.read_text())["epochs"]


def series(history: Sequence[dict[str, Any]], key: str) -> tuple[list[int], list[float]]:
    """(epochs, values) of one metric, skipping the epochs that did not log it.

    >>> series([{"epoch": 0, "metrics": {"a": 1.0}}, {"epoch": 1, "metrics": {}}], "a")
    ([1], [1.0])
    """
    pairs = [(int(r["epoch"]) + 1, float(r["metrics"][key])) for r in history if key in r["metrics"]]
    return [e for e, _ in pairs], [v for _, v in pairs]


def _panels(keys: set[str]) -> list[tuple[str, list[str]]]:
    """Which metrics go together: losses, then BLEU per rank (motion to language or the round trip)."""
    train_loss = "train/loss_epoch" if "train/loss_epoch" in keys else "train/loss"
    panels = [("loss", [k for k in (train_loss, "val/loss") if k in keys])]
    for part in ("joint_loss", "flag_loss"):
        found = [k for k in (f"train/{part}", f"val/{part}") if k in keys]
        if found:
            panels.append((part.replace("_", " "), found))
    for prefix, title in (("val/bleu_rank", "validation BLEU"), ("val/rt_bleu_rank", "round-trip BLEU")):
        found = sorted((k for k in keys if k.startswith(prefix)), key=lambda k: int(k[len(prefix) :]))
        if found:
            panels.append((title, found))
    return [(title, ks) for title, ks in panels if ks]


def plot_curves(history: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """One panel per metric family (training and validation loss, BLEU per rank) against the epoch."""
    from matplotlib.ticker import MaxNLocator

    plt = pyplot()

    if not history:
        raise UsageError("no epochs in the history: nothing to plot")
    keys = {k for record in history for k in record["metrics"]}
    panels = _panels(keys)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.5 * len(panels), 3.6), squeeze=False)
    for ax, (name, metric_keys) in zip(axes[0], panels):
        for key in metric_keys:
            epochs, values = series(history, key)
            ax.plot(epochs, values, marker="o" if len(epochs) < 30 else None, ms=3, lw=1.3, label=key)
        ax.set_xlabel("epoch")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save_figure(fig, path, title)
