"""Shared pieces of the Hydra apps: where the configs are, instantiating groups, run bookkeeping."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import DictConfig


def config_dir() -> str:
    """The project's ``conf/`` (``M2L_CONFIG_DIR`` overrides; the package is installed editable)."""
    path = Path(os.environ.get("M2L_CONFIG_DIR", Path(__file__).resolve().parents[3] / "conf"))
    if not (path / "train.yaml").is_file():
        raise FileNotFoundError(
            f"no Hydra configs at {path}: install the package editable from the repository (make setup) "
            "or set M2L_CONFIG_DIR to the repository's conf/ folder"
        )
    return str(path)


def instantiate_group(group: DictConfig | None) -> list[Any]:
    """Instantiate every entry of a group of named objects (callbacks, loggers) that has a target."""
    if not group:
        return []
    return [instantiate(entry) for entry in group.values() if entry is not None and "_target_" in entry]


def write_json(path: str | Path, payload: Any) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(payload, indent=2, default=float) + "\n")


def finish_wandb() -> None:
    """Close the wandb run, so that each multirun job is a run of its own."""
    try:
        import wandb
    except ImportError:  # pragma: no cover - wandb is a dependency
        return
    if wandb.run is not None:
        wandb.finish()
