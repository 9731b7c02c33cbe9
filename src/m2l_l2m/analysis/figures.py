"""Matplotlib without a screen, and the one way this package saves a figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | Path, title: str = "", dpi: int = 100, margins: dict | None = None) -> Path:
    """Title, tighten, write PNG (making its folder) and close the figure.

    :param margins: ``subplots_adjust`` arguments in place of ``tight_layout``, for a figure drawn
        often whose layout is fixed (tight_layout measures every tick label: a third of its time).
    """
    if title:
        fig.suptitle(title, fontsize=10)
    if margins is None:
        fig.tight_layout()
    else:
        fig.subplots_adjust(**margins)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path
