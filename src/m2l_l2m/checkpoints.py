"""Finding checkpoints: a file as given, or a training run's folder."""

from __future__ import annotations

import json
from pathlib import Path


def resolve_checkpoint_path(path: str | Path) -> Path:
    """A checkpoint file as given, or for a run folder of ``m2l-train`` its best checkpoint (from
    ``metrics.json``), else its ``checkpoints/last.ckpt``."""
    path = Path(path)
    if not path.is_dir():
        return path
    metrics = path / "metrics.json"
    if metrics.is_file():
        best = json.loads(metrics.read_text()).get("best_checkpoint")
        if best and Path(best).is_file():
            return Path(best)
    return path / "checkpoints" / "last.ckpt"
