"""The LightningDataModule shared by both directions."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import lightning as L
from torch.utils.data import DataLoader, Dataset, DistributedSampler

from m2l_l2m.data.clauses import learn_openers
from m2l_l2m.data.corpus import CorpusConfig, PreparedCorpus, cache_file, prepare_corpus
from m2l_l2m.data.datasets import AnnotationDataset, Collator, LengthBucketBatchSampler, MotionDataset
from m2l_l2m.data.mirror import NormalisedMirror
from m2l_l2m.data.motion import NormStats, downsampled_length
from m2l_l2m.data.root import ROOT_FEATURES, MotionLayout
from m2l_l2m.data.sharding import EvalShardSampler, world
from m2l_l2m.data.split import SPLITS
from m2l_l2m.data.step_clauses import StepClauseDataset, TrainingExamples
from m2l_l2m.data.synthetic.spec import KINDS
from m2l_l2m.data.text import Vocabulary
from m2l_l2m.errors import ConfigError

log = logging.getLogger(__name__)

EvalView = Literal["annotations", "motions"]


_SOURCES = ("kitml", "synthetic", "humanml3d")


def _check_source(source: str, path: str | None) -> None:
    """:raises ValueError: for an unknown source or one without its ``path``; FileNotFoundError."""
    if source not in _SOURCES:
        raise ConfigError(f"data.source must be one of {', '.join(_SOURCES)}, got {source!r}")
    if source == "synthetic":
        return
    what = {
        "kitml": "the KIT-ML release folder or zip (e.g. data.path=/data/2016-10-10.zip)",
        "humanml3d": "a folder in the HumanML3D layout (new_joint_vecs/, texts/, train.txt, ...)",
    }[source]
    if not path:
        raise ConfigError(f"data={source} needs data.path: {what}")
    if not Path(path).exists():
        raise FileNotFoundError(f"data.path does not exist: {path} ({what})")
    if source == "humanml3d":
        from m2l_l2m.data.humanml3d import is_humanml3d

        if not is_humanml3d(path):
            raise FileNotFoundError(f"data.path {path} is not in the HumanML3D layout: expected {what}")


def _checked_offsets(factor: int, train_offsets: Sequence[int] | None, eval_offset: int, pad_to: str | int,
                     views: Sequence[str]) -> list[int]:  # fmt: skip
    """The training offsets (None: all ``factor`` of them), once the down-sampling and batching
    settings are checked.

    :raises ConfigError: naming the ``data.*`` key that cannot be used.
    """
    if isinstance(factor, bool) or not isinstance(factor, int) or factor < 1:
        raise ConfigError(f"data.downsample_factor must be a whole number >= 1, got {factor!r}")
    offsets = list(range(factor)) if train_offsets is None else list(train_offsets)
    for o in [*offsets, eval_offset]:
        if not 0 <= o < factor:
            raise ConfigError(f"data.train_offsets, data.eval_offset: offsets must lie in [0, {factor}), got {o}")
    if not (pad_to in ("batch", "dataset") or (isinstance(pad_to, int) and pad_to > 0)):
        raise ConfigError(f"data.pad_to must be 'batch', 'dataset' or a positive number, got {pad_to!r}")
    for view in views:
        if view not in ("annotations", "motions"):
            raise ConfigError(f"data.val_views entries must be 'annotations' or 'motions', got {view!r}")
    return offsets


class MotionLanguageDataModule(L.LightningDataModule):
    """Padded, down-sampled motions and tokenised sentences from a KIT-ML release or the synthetic corpus.

    Training: each annotation with each of ``train_offsets`` versions of its motion.
    Validation/test: the ``annotations`` view (each annotation once, at ``eval_offset``) for losses,
    and the ``motions`` view (each motion once, with all its references) for decoding and BLEU.
    ``val_dataloader``/``test_dataloader`` give one loader per entry of ``val_views`` (in order;
    a single view gives a single loader); :meth:`eval_dataloader` gives any split and view.

    :param source: ``kitml`` (read ``path``), ``humanml3d`` (read the HumanML3D-layout folder
        ``path``: :mod:`m2l_l2m.data.humanml3d`) or ``synthetic`` (generate ``preset`` with ``seed``
        under ``data_root`` on first use, then reuse it).
    :param frame_rate: frames per second of a HumanML3D-layout folder (None: by its width).
    :param root_features: each motion's 44 joint angles are followed by the root block of
        :mod:`m2l_l2m.data.root` (velocity in the body frame, yaw rate), z-scored like the joints.
    :param mirror_augment: training also sees every annotation's mirror image (the motion mirrored
        across the body's sagittal plane, "left" and "right" swapped: :mod:`m2l_l2m.data.mirror`).
    :param repeat_steps: each training motion of several steps (a synthetic ``_steps`` corpus's)
        comes that many times per epoch; the others once.
    :param step_clauses: training also sees each step of the motions of several steps with the
        clause of its caption that names it (:mod:`m2l_l2m.data.step_clauses`; for the token model's
        generation a clause at a time).
    :param pad_to: ``batch`` (each batch's longest), ``dataset`` (the corpus's longest, as the
        paper: 300 steps at 10 Hz) or a number of steps.
    """

    def __init__(
        self,
        # the corpus: where it comes from and what of it is kept
        source: Literal["kitml", "synthetic", "humanml3d"] = "synthetic",
        path: str | None = None,
        preset: str = "small",
        data_root: str = "outputs/data",
        cache_dir: str | None = "outputs/cache",
        frame_rate: float | None = None,
        max_duration: float = 30.0,
        min_annotations: int = 1,
        split_fractions: Sequence[float] = (0.8, 0.1, 0.1),
        split_ids: str | None = None,
        min_word_count: int = 1,
        on_error: Literal["raise", "skip"] = "raise",
        # the motions: down-sampling, features, augmentation
        downsample_factor: int = 10,
        train_offsets: Sequence[int] | None = None,
        eval_offset: int = 0,
        root_features: bool = False,
        mirror_augment: bool = False,
        repeat_steps: int = 1,
        step_clauses: bool = False,
        # the batching
        pad_to: str | int = "batch",
        batch_size: int = 128,
        eval_batch_size: int | None = None,
        num_workers: int = 0,
        bucket_by_length: bool = False,
        val_views: Sequence[str] = ("annotations", "motions"),
        # the seeds: of the synthetic corpus, of the split, of the training order
        seed: int = 0,
        split_seed: int = 0,
        shuffle_seed: int = 0,
    ) -> None:
        super().__init__()
        _check_source(source, path)
        offsets = _checked_offsets(downsample_factor, train_offsets, eval_offset, pad_to, val_views)
        self.save_hyperparameters(logger=False)
        self.source, self.path, self.preset, self.data_root, self.cache_dir = source, path, preset, data_root, cache_dir
        self.factor, self.train_offsets, self.eval_offset = downsample_factor, offsets, eval_offset
        self.mirror_augment, self.repeat_steps = bool(mirror_augment), _checked_repeat(repeat_steps)
        self.step_clauses, self._openers = bool(step_clauses), None
        self.pad_to, self.batch_size, self.eval_batch_size = pad_to, batch_size, eval_batch_size or batch_size
        self.num_workers, self.bucket_by_length, self.val_views = num_workers, bucket_by_length, list(val_views)
        self.seed, self.shuffle_seed = seed, shuffle_seed
        self._corpus_fields = dict(
            max_duration=max_duration,
            min_annotations=min_annotations,
            split_fractions=tuple(split_fractions),
            split_seed=split_seed,
            split_ids=split_ids,
            min_word_count=min_word_count,
            on_error=on_error,
            root_features=bool(root_features),
            layout="humanml3d" if source == "humanml3d" else "kitml",
            frame_rate=frame_rate,
        )
        self.corpus: PreparedCorpus | None = None

    # -- corpus -------------------------------------------------------------------------------------
    def release_path(self) -> Path:
        """The release this module reads (for ``synthetic``, generated here on first call)."""
        if self.source in ("kitml", "humanml3d"):
            return Path(self.path)
        from m2l_l2m.data.synthetic import ensure_release

        return ensure_release(self.preset, self.seed, self.data_root)

    def corpus_config(self) -> CorpusConfig:
        return CorpusConfig(path=str(self.release_path()), **self._corpus_fields)

    def prepare_data(self) -> None:
        """Generate the synthetic release if needed and build the preprocessed cache (rank 0 only)."""
        if self.corpus is not None:
            return
        config = self.corpus_config()
        if self.cache_dir is not None and cache_file(config, self.cache_dir).is_file():
            return  # setup() loads it; no need to read it twice
        corpus = prepare_corpus(config, self.cache_dir, progress=True)
        if self.cache_dir is None:  # nothing to load from in setup(): keep what was built
            self.corpus = corpus

    def setup(self, stage: str | None = None) -> None:
        if self.corpus is None:
            self.corpus = prepare_corpus(self.corpus_config(), self.cache_dir)
            c = self.corpus
            log.info(
                "corpus: %s motions (%s), vocabulary %d, %d skipped",
                len(c.motion_ids),
                " / ".join(f"{s} {len(c.splits[s])}" for s in SPLITS),
                len(c.vocab),
                len(c.skipped),
            )

    def _require(self) -> PreparedCorpus:
        if self.corpus is None:
            raise RuntimeError("call setup() before asking for data")
        return self.corpus

    @property
    def vocab(self) -> Vocabulary:
        return self._require().vocab

    @property
    def norm(self) -> NormStats:
        return self._require().norm

    @property
    def num_joints(self) -> int:
        """F: the motion feature columns (the joints, and the root block with ``root_features``)."""
        return int(self._require().joints[0].shape[1])

    @property
    def layout(self) -> MotionLayout:
        """The F motion feature columns: the joints, then the root block with ``root_features``."""
        if self.source == "humanml3d":
            from m2l_l2m.data.humanml3d_features import feature_names

            return MotionLayout(feature_names(self.num_joints))
        joints = CorpusConfig.__dataclass_fields__["joints"].default
        return MotionLayout(tuple(joints), ROOT_FEATURES if self._corpus_fields["root_features"] else ())

    def max_motion_steps(self) -> int:
        """The longest down-sampled motion of the corpus (offset 0 is always the longest)."""
        return max(downsampled_length(j.shape[0], self.factor, 0) for j in self._require().joints)

    def _collator(self) -> Collator:
        if self.pad_to == "batch":
            return Collator(None)
        return Collator(self.max_motion_steps() if self.pad_to == "dataset" else int(self.pad_to))

    # -- datasets -----------------------------------------------------------------------------------
    def dataset(self, split: str, view: EvalView | Literal["train"] = "annotations") -> Dataset:
        """``train`` (every annotation x every training offset), ``annotations`` or ``motions``."""
        c = self._require()
        if split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
        indices = c.splits[split]
        if view == "train":
            mirror = NormalisedMirror.of(self.layout.names, c.norm) if self.mirror_augment else None
            annotations = AnnotationDataset(c, self._repeated(indices), self.train_offsets, self.factor, mirror=mirror)
            if not self.step_clauses:
                return annotations
            steps = StepClauseDataset(c, indices, self.train_offsets, self.factor, self.clause_openers())
            log.info("data.step_clauses: %d step examples; %d captions not cut into their motion's steps",
                     len(steps), steps.skipped)  # fmt: skip
            return TrainingExamples(annotations, steps)
        if view == "annotations":
            return AnnotationDataset(c, indices, [self.eval_offset], self.factor)
        if view == "motions":
            return MotionDataset(c, indices, self.eval_offset, self.factor)
        raise ValueError(f"view must be 'train', 'annotations' or 'motions', got {view!r}")

    def _repeated(self, indices: list[int]) -> list[int]:
        """The training motions, each of several steps (synthetic ``steps`` in its meta) ``repeat_steps``
        times: a larger share of their captions in every epoch."""
        if self.repeat_steps == 1:
            return indices
        meta = self._require().meta
        several = lambda i: bool((meta[i].get("synthetic") or {}).get("steps"))  # noqa: E731
        return [i for i in indices for _ in range(self.repeat_steps if several(i) else 1)]

    def _loader(self, dataset: Dataset, batch_size: int, train: bool, shard: bool = True) -> DataLoader:
        """A loader sharded between distributed ranks (see :mod:`m2l_l2m.data.sharding`): training
        shuffled and padded to equal shards, evaluation in order with every example on one rank.
        ``shard=False``: the whole dataset whatever the process group (rank-0 analysis)."""
        common: dict[str, Any] = dict(
            collate_fn=self._collator(), num_workers=self.num_workers, persistent_workers=self.num_workers > 0
        )
        rank, world_size = world() if shard else (0, 1)
        if self.bucket_by_length:
            batches = LengthBucketBatchSampler(dataset.motion_lengths(), batch_size, shuffle=train,
                                               seed=self.shuffle_seed, even_ranks=train, rank=rank,
                                               world_size=world_size)  # fmt: skip
            return DataLoader(dataset, batch_sampler=batches, **common)
        if world_size == 1:
            return DataLoader(dataset, batch_size=batch_size, shuffle=train, **common)
        if train:
            sampler = DistributedSampler(dataset, world_size, rank, shuffle=True, seed=self.shuffle_seed)
        else:
            sampler = EvalShardSampler(len(dataset), rank, world_size)
        return DataLoader(dataset, batch_size=batch_size, sampler=sampler, **common)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.dataset("train", "train"), self.batch_size, train=True)

    def val_dataloader(self) -> DataLoader | list[DataLoader]:
        loaders = [self.eval_dataloader("val", view) for view in self.val_views]
        return loaders[0] if len(loaders) == 1 else loaders

    def test_dataloader(self) -> DataLoader | list[DataLoader]:
        loaders = [self.eval_dataloader("test", view) for view in self.val_views]
        return loaders[0] if len(loaders) == 1 else loaders

    def eval_dataloader(self, split: str, view: EvalView = "motions", shard: bool = True) -> DataLoader:
        """A split in fixed order: each motion once (``motions``) or each annotation once (under
        torch.distributed, this rank's share unless ``shard=False``)."""
        return self._loader(self.dataset(split, view), self.eval_batch_size, train=False, shard=shard)

    # -- checkpoints --------------------------------------------------------------------------------
    def checkpoint_state(self) -> dict[str, Any]:
        """What a checkpoint must carry to be used without the data: vocabulary, statistics, config."""
        c = self._require()
        return {
            "vocab": c.vocab.words,
            "norm": c.norm.to_dict(),
            "data_config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.hparams.items()},
            "joints": list(self.layout.joints),
            "root_features": list(self.layout.root),
            "clause_openers": sorted(self.clause_openers()),
            "step_kinds": list(KINDS),
        }

    def clause_openers(self) -> frozenset[str]:
        """The words that open a clause in the training annotations (:func:`~m2l_l2m.data.clauses.learn_openers`)."""
        c = self._require()
        if self._openers is None:
            self._openers = learn_openers(a.split() for i in c.splits["train"] for a in c.annotations[i])
        return self._openers


def _checked_repeat(repeat_steps: object) -> int:
    """:raises ConfigError: unless ``data.repeat_steps`` is a whole number >= 1."""
    if not isinstance(repeat_steps, int) or repeat_steps < 1:
        raise ConfigError(f"data.repeat_steps must be a whole number >= 1, got {repeat_steps!r}")
    return repeat_steps
