"""Shared pieces of the Hydra apps: where the configs are, instantiating groups, run bookkeeping."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import DictConfig, ListConfig, OmegaConf

from m2l_l2m.analysis.sweep import direction_of  # ${direction_of:...}: Optuna's direction, the summary's order
from m2l_l2m.decoding.config import register_configs
from m2l_l2m.errors import ConfigError
from m2l_l2m.jsonfile import write_json  # noqa: F401 - the commands' import of it

# the decoding settings' schemas (the model configs' defaults lists name them): stored before any
# config is composed, which for @hydra.main is when the decorated function is called
register_configs()


def config_dir() -> str:
    """The project's ``conf/``: ``M2L_CONFIG_DIR`` where set, else the package's ``conf`` (in the
    repository a link to the top-level ``conf/``; in an installed wheel a copy of it)."""
    path = Path(os.environ.get("M2L_CONFIG_DIR", Path(__file__).resolve().parents[1] / "conf"))
    if not (path / "train.yaml").is_file():
        raise FileNotFoundError(
            f"no Hydra configs at {path}: reinstall the package (make setup, or pip install .) "
            "or set M2L_CONFIG_DIR to the repository's conf/ folder"
        )
    return str(path)


def sweep_values(value: Any) -> str:
    """A grid axis as the basic sweeper's value string: a list sweeps its items, anything else is
    one value (null included).

    >>> sweep_values([1, 2]), sweep_values(None), sweep_values(0.4), sweep_values([None, 25])
    ('1,2', 'null', '0.4', 'null,25')
    """
    items = list(value) if isinstance(value, (list, tuple, ListConfig)) else [value]
    return ",".join("null" if v is None else str(v) for v in items)


def grid_axis(name: str, axes: Any, values: Any, current: Any) -> str:
    """One axis of the paper grid: its values when ``axes`` is ``all`` or names it, else the
    config's current value (a no-op override, so the experiment's own setting stays).

    >>> grid_axis("lr", ["lr"], [1e-3, 3e-3], 1e-3), grid_axis("dropout", ["lr"], [0.2, 0.4], 0.4)
    ('0.001,0.003', '0.4')
    >>> grid_axis("dropout", "all", [0.2, 0.4], 0.4)
    '0.2,0.4'
    """
    chosen = axes == "all" or (isinstance(axes, (list, tuple, ListConfig)) and name in list(axes)) or axes == name
    return sweep_values(values if chosen else current)


def register_resolvers() -> None:
    """``${sweep_values:...}``, ``${grid_axis:...}`` and ``${direction_of:...}`` for the hparams_search configs."""
    for name, fn in (("sweep_values", sweep_values), ("grid_axis", grid_axis), ("direction_of", direction_of)):
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, fn)


def instantiate_group(group: DictConfig | None) -> list[Any]:
    """Instantiate every entry of a group of named objects (callbacks, loggers) that has a target."""
    if not group:
        return []
    return [instantiate(entry) for entry in group.values() if entry is not None and "_target_" in entry]


def finish_wandb() -> None:
    """Close the wandb run, so that each multirun job is a run of its own. A process that never
    imported wandb has no run: importing it here only to find none took 0.6 s a job."""
    wandb = sys.modules.get("wandb")
    if wandb is not None and getattr(wandb, "run", None) is not None:
        wandb.finish()


_REQUIRED_HINTS = {
    "data.path": "the KIT-ML release folder or zip, e.g. data.path=/data/2016-10-10.zip "
    "(or data=synthetic for the embedded corpus)",
    "ckpt_path": "a checkpoint of m2l-train or its run folder, e.g. ckpt_path=outputs/train/m2l/runs/<time>",
}


def require_values(cfg: DictConfig) -> None:
    """Refuse a config with mandatory values (``???``) left unset, in one line that says what to pass
    (rather than OmegaConf's MissingMandatoryValue deep inside instantiation).

    :raises ValueError: naming each missing key.
    """
    missing = sorted(OmegaConf.missing_keys(cfg))
    if missing:
        parts = [f"{key} is required: {_REQUIRED_HINTS.get(key, f'pass {key}=...')}" for key in missing]
        raise ConfigError("; ".join(parts))
