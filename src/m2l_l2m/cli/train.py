"""``m2l-train``: the Hydra training app for both directions (``task=m2l`` | ``task=l2m``)."""

from __future__ import annotations

import json
import logging
import math
import sys
from pathlib import Path
from typing import Any

import hydra
import lightning as L
from hydra.core.hydra_config import HydraConfig
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from lightning.pytorch.callbacks import LearningRateMonitor
from lightning.pytorch.utilities.exceptions import SIGTERMException
from omegaconf import DictConfig, OmegaConf, open_dict

from m2l_l2m.checkpoints import SafeCheckpointIO
from m2l_l2m.cli.hydra_app import (
    config_dir,
    finish_wandb,
    instantiate_group,
    register_resolvers,
    require_values,
    write_json,
)
from m2l_l2m.errors import ConfigError, M2LError
from m2l_l2m.lit.callbacks import RunRecord
from m2l_l2m.lit.random_state import RandomStateCheckpoint

log = logging.getLogger("m2l_l2m.train")
register_resolvers()


def resolve_checkpoint(
    ckpt_path: str | None, output_dir: Path, output_root: Path, task: str, multirun: bool = False
) -> str | None:
    """``last``: this run's ``last.ckpt``, else (single runs only) the newest ``last.ckpt`` of this
    task under ``output_root``. A multirun job only ever resumes its own folder's checkpoint and
    starts afresh without one: another job's checkpoint has other hyperparameters."""
    if ckpt_path in (None, "", "null"):
        return None
    if ckpt_path != "last":
        if not Path(ckpt_path).is_file():
            raise FileNotFoundError(f"ckpt_path does not exist: {ckpt_path}")
        return ckpt_path
    own = output_dir / "checkpoints" / "last.ckpt"
    if own.is_file():
        return str(own)
    if multirun:
        log.info("ckpt_path=last: no last.ckpt in this job's folder %s, starting afresh", output_dir)
        return None
    candidates = sorted(
        (output_root / "train" / task).glob("*/*/checkpoints/last.ckpt"), key=lambda p: p.stat().st_mtime
    )
    candidates += sorted(
        (output_root / "train" / task).glob("*/*/*/checkpoints/last.ckpt"), key=lambda p: p.stat().st_mtime
    )
    if not candidates:
        raise FileNotFoundError(f"ckpt_path=last: no last.ckpt under {output_root / 'train' / task}")
    newest = max(candidates, key=lambda p: p.stat().st_mtime)
    log.info("resuming from %s", newest)
    return str(newest)


def finished_result(cfg: DictConfig, output_dir: Path) -> float | None:
    """With ``ckpt_path=last``, a run folder whose metrics.json records all ``max_epochs`` as done
    needs no training: its recorded metric (``None``: train). This makes rerunning a killed sweep
    in its own folder redo only the jobs that did not finish."""
    path = output_dir / "metrics.json"
    if cfg.get("ckpt_path") != "last" or not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except json.JSONDecodeError:
        return None
    if record.get("status") != "finished" or record.get("epochs", 0) < (cfg.trainer.get("max_epochs") or 0):
        return None
    value = record.get("metrics", {}).get(cfg.get("optimized_metric") or "")
    log.info("already finished (%s): %s = %s, nothing to train", path, cfg.get("optimized_metric"), value)
    return math.nan if value is None else float(value)


def roundtrip_arguments(cfg: DictConfig) -> dict[str, Any]:
    """The ``roundtrip`` group's settings as the module's arguments, for a module that has a round
    trip (the language-to-motion ones); nothing for the others."""
    import inspect

    from hydra.utils import get_class

    parameters = inspect.signature(get_class(cfg.model._target_).__init__).parameters
    if "roundtrip_m2l_ckpt" not in parameters or "roundtrip" not in cfg:
        return {}
    r = cfg.roundtrip
    return {"roundtrip_m2l_ckpt": r.m2l_ckpt, "roundtrip_every_n_epochs": r.every_n_epochs,
            "roundtrip_max_sentences": r.max_sentences}  # fmt: skip


def train(cfg: DictConfig) -> float | None:
    """Build data, module, callbacks, loggers and trainer from ``cfg``; fit; return the optimised metric."""
    require_values(cfg)
    output_dir = Path(cfg.paths.output_dir)
    done = finished_result(cfg, output_dir)
    if done is not None:
        return done
    if cfg.get("seed") is not None:
        L.seed_everything(cfg.seed, workers=True)
    datamodule = instantiate(cfg.data)
    datamodule.prepare_data()
    datamodule.setup("fit")
    module = instantiate(cfg.model, data_state=datamodule.checkpoint_state(), **roundtrip_arguments(cfg))
    if hasattr(module, "parameter_report"):
        log.info("parameters: %s", module.parameter_report())
    loggers = instantiate_group(cfg.get("logger"))
    fall_back_without_round_trip(cfg)
    record = RunRecord(output_dir / "metrics.json", cfg.task.name, cfg.get("optimized_metric"))
    callbacks = [*without_logger_callbacks(instantiate_group(cfg.get("callbacks")), loggers), record,
                 RandomStateCheckpoint()]  # fmt: skip
    trainer = instantiate(cfg.trainer, callbacks=callbacks, logger=loggers or False, plugins=[SafeCheckpointIO()])
    refuse_relaunching_ddp_in_multirun(trainer)
    for logger in loggers:
        logger.log_hyperparams(OmegaConf.to_container(cfg, resolve=True))
    ckpt = resolve_checkpoint(cfg.get("ckpt_path"), output_dir, Path(cfg.paths.output_root), cfg.task.name,
                              multirun=_multirun())  # fmt: skip
    try:
        trainer.fit(module, datamodule=datamodule, ckpt_path=ckpt)
    except SIGTERMException as err:  # a SystemExit without a code: the run would end with status 0
        raise RunInterrupted(
            f"stopped by SIGTERM in epoch {trainer.current_epoch + 1}; resume with the same command and ckpt_path=last"
        ) from err
    found = trainer.callback_metrics.get(cfg.get("optimized_metric") or "")  # rank 0's, also after spawning
    value = None if found is None else float(found)
    log.info("done: %s = %s; outputs in %s", cfg.get("optimized_metric"), value, output_dir)
    return value


class RunInterrupted(RuntimeError):
    """Training stopped before its end by a signal (SIGTERM: a scheduler's preemption, ``kill``)."""


def without_logger_callbacks(callbacks: list, loggers: list) -> list:
    """Without a logger (``logger=none``), leave out the callbacks that need one (Lightning's
    learning-rate monitor raises), saying so, rather than fail inside Lightning."""
    if loggers:
        return callbacks
    kept = [c for c in callbacks if not isinstance(c, LearningRateMonitor)]
    if len(kept) < len(callbacks):
        log.info("logger=none: the learning-rate monitor is left out (it needs a logger)")
    return kept


def fall_back_without_round_trip(cfg: DictConfig) -> None:
    """A checkpoint chosen by the validation round trip (``val/rt_*``) needs ``roundtrip.m2l_ckpt``;
    without one, choose by ``val/loss`` and say so, rather than fail after the first epoch."""
    checkpoint = (cfg.get("callbacks") or {}).get("model_checkpoint")
    if not checkpoint or not str(checkpoint.get("monitor") or "").startswith("val/rt_"):
        return
    if cfg.get("roundtrip", {}).get("m2l_ckpt"):
        return
    log.warning(
        "the best checkpoint follows %s, which needs roundtrip.m2l_ckpt; without one it follows val/loss",
        checkpoint.monitor,
    )
    with open_dict(cfg):
        checkpoint.monitor, checkpoint.mode = "val/loss", "min"


def _multirun() -> bool:
    return HydraConfig.initialized() and HydraConfig.get().mode.name == "MULTIRUN"


def refuse_relaunching_ddp_in_multirun(trainer: L.Trainer) -> None:
    """Lightning's ``ddp`` starts ranks 1.. by re-running the command line; inside a Hydra multirun
    that re-runs the whole sweep (Lightning's bug report #11300). Spawned processes, or processes that
    SLURM/torchrun started, are fine."""
    from lightning.pytorch.strategies.launchers import _SubprocessScriptLauncher

    if not _multirun():
        return
    if isinstance(getattr(trainer.strategy, "launcher", None), _SubprocessScriptLauncher):
        raise ConfigError(
            "trainer=ddp re-runs the command for each extra device, which breaks a Hydra multirun; use "
            "trainer=ddp_spawn_gpu (or ddp_sim on CPUs), or hydra/launcher=slurm (SLURM starts the processes) "
            "with hydra.launcher.tasks_per_node equal to trainer.devices"
        )


def _record_failure(cfg: DictConfig, err: BaseException) -> None:
    """A failed multirun job leaves its error in its folder (metrics.json, status failed)."""
    write_json(
        Path(cfg.paths.output_dir) / "metrics.json",
        {
            "task": cfg.task.name,
            "status": "failed",
            "error": f"{type(err).__name__}: {err}",
            "metrics": {},
            "optimized_metric": cfg.get("optimized_metric"),
        },  # fmt: skip
    )


def _optuna_sweep() -> bool:
    return _multirun() and "optuna" in str(HydraConfig.get().sweeper.get("_target_", "")).lower()


def _failed_job(cfg: DictConfig, err: Exception) -> float:
    """A failed multirun job is logged and recorded in its folder, and the sweep goes on: the
    basic sweeper stops at a job that raises, so the job returns NaN; the Optuna sweeper stops at
    a NaN (optuna 2.10 refuses to tell it), so the job raises and the trial is marked failed
    (``max_failure_rate: 1.0`` in hparams_search/optuna.yaml keeps the study going)."""
    log.exception("job failed: %s", err)
    _record_failure(cfg, err)
    if _optuna_sweep():
        raise err
    return math.nan


@hydra.main(version_base="1.3", config_path=config_dir(), config_name="train")
def main(cfg: DictConfig) -> float | None:
    """One training run; in a multirun a failing job does not end the sweep (:func:`_failed_job`)."""
    try:
        return train(cfg)
    except RunInterrupted as err:
        if _multirun():
            return _failed_job(cfg, err)
        log.error("%s", err)
        print(f"m2l-train: {err}", file=sys.stderr)
        sys.exit(128 + 15)
    except (M2LError, FileNotFoundError, FloatingPointError, InstantiationException) as err:
        # Hydra wraps what a constructor raised ("Error in call to target ...: ...; full_key: ...")
        cause = err.__cause__ if isinstance(err, InstantiationException) and err.__cause__ else err
        if _multirun():
            return _failed_job(cfg, err)
        if not isinstance(cause, (M2LError, FileNotFoundError, FloatingPointError)):
            raise  # a bug in a constructor: its traceback
        log.error("%s", cause)
        sys.exit(f"m2l-train: error: {cause}")
    except Exception as err:
        if not _multirun():
            raise
        return _failed_job(cfg, err)
    finally:
        finish_wandb()


if __name__ == "__main__":
    main()
