"""Training callbacks that write pictures: the per-epoch history and its curves, generated-motion
trajectories, the t-SNE of context vectors. Each writes PNG files into the run folder and hands
them to every logger that takes images (wandb); CSV-only runs keep the files."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback

from m2l_l2m.analysis.curves import CURVES_FILE, HISTORY_FILE, plot_curves

log = logging.getLogger(__name__)


def log_image_files(trainer: L.Trainer, key: str, paths: Sequence[Path], captions: Sequence[str] | None = None) -> None:
    """Give PNG files to every logger with a ``log_image`` (wandb); the others keep only the files."""
    for logger in trainer.loggers:
        if hasattr(logger, "log_image"):
            kwargs = {"caption": list(captions)} if captions else {}
            logger.log_image(key=key, images=[str(p) for p in paths], step=trainer.global_step, **kwargs)


def _run_dir(trainer: L.Trainer, dirpath: str | None) -> Path:
    return Path(dirpath or trainer.default_root_dir)


def _write_json(path: Path, payload: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=1) + "\n")


def _never_fatal(what: str, fn: Callable[[], object]) -> None:
    """A picture that cannot be drawn is a warning, never the end of a training run."""
    try:
        fn()
    except Exception as err:  # plotting and t-SNE must not lose a run's checkpoints
        log.warning("%s skipped: %s: %s", what, type(err).__name__, err)


class RunRecord(Callback):
    """``metrics.json`` of a finished fit: task, epochs, final metrics, best and last checkpoint.

    Written when fitting ends, in the process that did the work (rank 0), because with spawned
    DDP processes the launching process never sees the epoch count or the checkpoint scores.
    """

    def __init__(self, path: str | Path, task: str, optimized_metric: str | None) -> None:
        self.path, self.task, self.optimized_metric = Path(path), task, optimized_metric

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.is_global_zero:
            return
        best = next((c for c in trainer.checkpoint_callbacks if getattr(c, "monitor", None)), None)
        score = getattr(best, "best_model_score", None)
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if torch.as_tensor(v).numel() == 1}
        if not metrics:  # resumed from a checkpoint of the final epoch: nothing ran, the history knows
            history = next((c for c in trainer.callbacks if isinstance(c, MetricHistory) and c.epochs), None)
            metrics = dict(history.epochs[-1]["metrics"]) if history else {}
        record = {
            "task": self.task,
            "status": "finished",
            "epochs": trainer.current_epoch,
            "metrics": metrics,
            "optimized_metric": self.optimized_metric,
            "best": {"monitor": getattr(best, "monitor", None), "score": None if score is None else float(score)},
            "best_checkpoint": getattr(best, "best_model_path", None) or None,
            "last_checkpoint": str(self.path.parent / "checkpoints" / "last.ckpt"),
        }
        _write_json(self.path, record)


class MetricHistory(Callback):
    """Epoch-level metrics of a run in ``<dir>/history.json`` (rewritten each epoch) and, when
    fitting ends, the training curves in ``<dir>/curves.png``.

    The history is part of the checkpoint (``state_dict``), so a resumed run continues it.
    Validation metrics are recorded only in epochs that validated, and (for modules that keep
    ``logged_names``) only metrics logged in that epoch.
    """

    def __init__(self, dirpath: str | None = None, plot: bool = True) -> None:
        self.dirpath, self.plot = dirpath, plot
        self.epochs: list[dict[str, Any]] = []
        self._validated = False

    def on_train_epoch_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if isinstance(getattr(pl_module, "logged_names", None), set):
            pl_module.logged_names.clear()  # also forgets what the sanity check logged

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._validated = self._validated or not trainer.sanity_checking

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        keep = ("train/", "val/") if self._validated else ("train/",)
        logged = getattr(pl_module, "logged_names", None)  # this epoch's names: callback_metrics keeps old ones

        def fresh(key: str) -> bool:
            return logged is None or key in logged or key.removesuffix("_epoch") in logged

        metrics = {
            k: float(v)
            for k, v in trainer.callback_metrics.items()
            if k.startswith(keep) and not k.endswith("_step") and fresh(k) and torch.as_tensor(v).numel() == 1
        }
        self._validated = False
        self.epochs = [r for r in self.epochs if r["epoch"] != trainer.current_epoch]
        self.epochs.append({"epoch": trainer.current_epoch, "step": trainer.global_step, "metrics": metrics})
        if trainer.is_global_zero:
            _write_json(_run_dir(trainer, self.dirpath) / HISTORY_FILE, {"epochs": self.epochs})

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not (self.plot and trainer.is_global_zero and self.epochs):
            return

        def draw() -> None:
            title = f"{pl_module.task}: {len(self.epochs)} epochs"
            path = plot_curves(self.epochs, _run_dir(trainer, self.dirpath) / CURVES_FILE, title=title)
            log_image_files(trainer, "curves", [path])
            log.info("training curves: %s", path)

        _never_fatal("training curves", draw)

    def state_dict(self) -> dict[str, Any]:
        return {"epochs": self.epochs}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.epochs = list(state_dict.get("epochs", []))


class GeneratedMotionPlots(Callback):
    """Language to motion: every ``every_n_epochs`` epochs (None: as often as the module's round
    trip, ``roundtrip.every_n_epochs``; and the last epoch), the W ranked motions
    generated for the first ``sentences`` validation sentences, joint by joint against the
    recording, in ``<dir>/plots/trajectories_epoch<E>_<k>.png``, and a stick-figure filmstrip of the
    rank-1 motion above the recorded one, ``filmstrip_epoch<E>_<k>.png``; both go to every logger
    that takes images. Does nothing for motion to language."""

    def __init__(
        self,
        every_n_epochs: int | None = None,
        sentences: int = 2,
        dirpath: str | None = None,
        filmstrip_frames: int = 8,
    ) -> None:
        self.every_n_epochs, self.sentences, self.dirpath = every_n_epochs, sentences, dirpath
        self.filmstrip_frames = filmstrip_frames

    @torch.no_grad()
    def on_validation_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if getattr(pl_module, "task", None) not in ("l2m", "l2m_tokens") or not trainer.is_global_zero:
            return
        every = self.every_n_epochs if self.every_n_epochs is not None else getattr(pl_module, "roundtrip_every", 5)
        if not pl_module.epoch_due(every):
            return
        tag = f"epoch{trainer.current_epoch:03d}"
        # a new DataLoader iterator draws its base seed from the global generator: fork it, so
        # that drawing pictures leaves the training's random stream (dropout, shuffling) as it was
        with torch.random.fork_rng(devices=[]):
            _never_fatal("generated-motion plots", lambda: self.plot(trainer, pl_module, tag))

    def plot(self, trainer: L.Trainer, pl_module: Any, tag: str) -> list[Path]:
        from m2l_l2m.analysis.render import clip_from_angles, render_filmstrip
        from m2l_l2m.analysis.trajectories import plot_trajectories
        from m2l_l2m.decoding.generate import to_radians

        batch = next(iter(trainer.datamodule.eval_dataloader("val", "annotations", shard=False)))
        n = min(self.sentences, len(batch))
        device = pl_module.device
        result = pl_module.generate(batch.words[:n].to(device), batch.word_lengths[:n].to(device))
        layout = pl_module.layout
        joints = layout.joints
        paths, strips, captions = [], [], []
        for i in range(n):
            ranked = [layout.joint_part(to_radians(result.frames[i, k], max(1, int(result.lengths[i, k])),
                                                   pl_module.norm)) for k in range(result.frames.shape[1])]  # fmt: skip
            recorded = layout.joint_part(to_radians(batch.motion[i], int(batch.motion_lengths[i]), pl_module.norm))
            caption = f'"{batch.texts[i]}" (motion {batch.motion_ids[i]}, {tag})'
            plots = _run_dir(trainer, self.dirpath) / "plots"
            paths.append(plot_trajectories(ranked, joints, plots / f"trajectories_{tag}_{i}.png", title=caption,
                                           reference=recorded))  # fmt: skip
            clips = [clip_from_angles(ranked[0], joints, title=f"generated, rank 1: {caption}"),
                     clip_from_angles(recorded, joints, title="recorded")]  # fmt: skip
            strips.append(render_filmstrip(clips, plots / f"filmstrip_{tag}_{i}.png", frames=self.filmstrip_frames))
            captions.append(caption)
        log_image_files(trainer, "val/generated_motions", paths, captions)
        log_image_files(trainer, "val/generated_filmstrips", strips, captions)
        return paths + strips


class ContextVectorTsne(Callback):
    """When fitting ends: t-SNE pictures of a split's context vectors (by kind, walking motions by
    direction) in ``<dir>/analysis/``, as ``m2l analyze tsne`` draws them."""

    def __init__(self, split: str = "val", dirpath: str | None = None, seed: int = 0) -> None:
        self.split, self.dirpath, self.seed = split, dirpath, seed

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.is_global_zero or trainer.datamodule is None:
            return
        from m2l_l2m.analysis.tsne import tsne_pictures

        def draw() -> None:
            paths = tsne_pictures(pl_module, trainer.datamodule, self.split,
                                  _run_dir(trainer, self.dirpath) / "analysis", seed=self.seed)  # fmt: skip
            log_image_files(trainer, "analysis/tsne", paths, [p.stem for p in paths])

        _never_fatal("t-SNE of the context vectors", draw)
