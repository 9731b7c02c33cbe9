"""From a release on disk to the preprocessed corpus: filter, split, z-score, vocabulary; cached.

The cache holds the joint angles at the original 100 Hz, already z-scored, so that every offset of
the 10 Hz down-sampling is a cheap strided view at batch time.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from filelock import FileLock

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.joints import KITML_JOINTS
from m2l_l2m.data.kitml import OnError, Record, ReleaseSource, SkippedRecord, iter_release
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import motion_columns
from m2l_l2m.data.split import SPLITS, read_split_lists, split_by_motion
from m2l_l2m.data.stats import MotionSummary, before_after, passes_filter
from m2l_l2m.data.text import Vocabulary, normalize
from m2l_l2m.errors import ConfigError

log = logging.getLogger(__name__)

CACHE_VERSION = 1
LAYOUTS = ("kitml", "humanml3d")


@dataclass(frozen=True)
class CorpusConfig:
    """Every setting that changes the preprocessed corpus (and so its cache key).

    :ivar path: release folder or zip.
    :ivar max_duration: motions of this many seconds or more are dropped (paper: 30).
    :ivar min_annotations: motions with fewer annotations are dropped (paper: 1).
    :ivar split_fractions: train/val/test fractions by motion (paper: 0.8/0.1/0.1).
    :ivar split_seed: seed of the split.
    :ivar split_ids: a folder with published ``train``/``val``/``test`` ID lists, used instead.
    :ivar min_word_count: training-split words seen fewer times map to UNK.
    :ivar on_error: ``raise`` at the first bad record, or ``skip`` it and count it.
    :ivar root_features: append the root-motion block (:mod:`m2l_l2m.data.root`) to each motion's
        joint angles; a motion without a root trajectory is then a bad record.
    :ivar layout: ``kitml`` (MMM files, :mod:`m2l_l2m.data.kitml`) or ``humanml3d`` (feature
        vectors and captions, :mod:`m2l_l2m.data.humanml3d`; ``joints`` and ``root_features`` unused).
    :ivar frame_rate: the HumanML3D layout's frames per second (None: 12.5 for 251 features, 20 for 263).
    """

    path: str
    max_duration: float = 30.0
    min_annotations: int = 1
    split_fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)
    split_seed: int = 0
    split_ids: str | None = None
    min_word_count: int = 1
    on_error: OnError = "raise"
    joints: tuple[str, ...] = KITML_JOINTS
    root_features: bool = False
    layout: str = "kitml"
    frame_rate: float | None = None


@dataclass
class PreparedCorpus:
    """The filtered, split and normalised corpus.

    :ivar motion_ids: kept motions, sorted, length N.
    :ivar joints: N tensors [T_i, F] float32, z-scored, at the release's 100 Hz: the J joint angles,
        then with ``root_features`` the 4 root columns (F = J + 4).
    :ivar annotations: N lists of normalised annotation strings (tokens joined by spaces).
    :ivar splits: split name -> indices into the lists above.
    :ivar vocab: built from the training annotations.
    :ivar norm: statistics of the training motions.
    :ivar meta: N meta dicts from ``<id>_meta.json``.
    :ivar stats: ``{"before": ..., "after": ...}`` corpus statistics.
    :ivar skipped: records passed over under ``on_error="skip"``, and motions lacking joints.
    """

    motion_ids: list[str]
    joints: list[torch.Tensor]
    annotations: list[list[str]]
    splits: dict[str, list[int]]
    vocab: Vocabulary
    norm: NormStats
    meta: list[dict[str, Any]]
    stats: dict[str, dict[str, float | int]]
    skipped: list[SkippedRecord] = field(default_factory=list)
    dropped_by_split_lists: int = 0

    def split_ids(self, split: str) -> list[str]:
        return [self.motion_ids[i] for i in self.splits[split]]


def cache_key(config: CorpusConfig, source: ReleaseSource) -> str:
    """Hash of the config, the release's file listing (names, sizes, mtimes) and the cache format."""
    if config.layout == "humanml3d":
        from m2l_l2m.data.humanml3d import fingerprint

        files = fingerprint(config.path)
    else:
        files = source.fingerprint()
    payload = {
        "version": CACHE_VERSION,
        "config": {**dataclasses.asdict(config), "path": str(Path(config.path).resolve())},
        "files": files,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:16]


def cache_file(config: CorpusConfig, cache_dir: str | Path) -> Path:
    """Where the preprocessed corpus of ``config`` is (or would be) cached."""
    with ReleaseSource(config.path) as source:
        return Path(cache_dir) / f"corpus-{cache_key(config, source)}.pt"


def prepare_corpus(config: CorpusConfig, cache_dir: str | Path | None = None, progress: bool = False) -> PreparedCorpus:
    """Load the preprocessed corpus from ``cache_dir`` or build it (and write the cache).

    Processes that share ``cache_dir`` (a joblib sweep's jobs) take turns through a file lock: the
    first builds and writes the cache, the others then load it. A cache file whose checksum does
    not match (truncated, damaged) is rebuilt with a warning, never loaded.

    :raises FileNotFoundError: when the release path does not exist.
    :raises DataFormatError: on the first bad record under ``on_error="raise"``.
    """
    path = cache_file(config, cache_dir) if cache_dir is not None else None
    if path is None:
        return _build_timed(config, progress)
    path.parent.mkdir(parents=True, exist_ok=True)
    with FileLock(str(path) + ".lock"):
        if path.is_file():
            corpus = _load_checked(path)
            if corpus is not None:
                return corpus
        corpus = _build_timed(config, progress)
        _save(corpus, path)
    return corpus


def _build_timed(config: CorpusConfig, progress: bool) -> PreparedCorpus:
    started = time.perf_counter()
    corpus = build_corpus(config, progress=progress)
    log.info("preprocessed %d motions in %.1f s", len(corpus.motion_ids), time.perf_counter() - started)
    return corpus


def _digest_file(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            digest.update(block)
    return digest.hexdigest()


def _load_checked(path: Path) -> PreparedCorpus | None:
    """The cached corpus, or None (files removed, a warning logged) when its checksum is missing or
    wrong or it cannot be read."""
    digest = _digest_file(path)
    try:
        if not digest.is_file() or digest.read_text().strip() != _sha256(path):
            raise ValueError("its checksum does not match (truncated or damaged)")
        log.info("loading preprocessed corpus from %s", path)
        return _load(path)
    except Exception as err:  # a damaged cache must never stop a run: it is rebuilt
        log.warning("the corpus cache %s cannot be used (%s); rebuilding it", path, err)
        path.unlink(missing_ok=True)
        digest.unlink(missing_ok=True)
        return None


@dataclass
class _Collected:
    """What reading a release gives, before the split and the statistics."""

    ids: list[str] = field(default_factory=list)
    parents: dict[str, str] = field(default_factory=dict)
    columns: list[np.ndarray] = field(default_factory=list)
    annotations: list[list[str]] = field(default_factory=list)
    metas: list[dict[str, Any]] = field(default_factory=list)
    summaries: list[MotionSummary] = field(default_factory=list)
    skipped: list[SkippedRecord] = field(default_factory=list)

    def add(
        self, motion_id: str, columns: np.ndarray, annotations: list[str], meta: dict[str, Any], parent: str
    ) -> None:
        self.ids.append(motion_id)
        self.parents[motion_id] = parent
        self.columns.append(columns)
        self.annotations.append([normalize(a) for a in annotations])
        self.metas.append(meta)


def build_corpus(config: CorpusConfig, progress: bool = False) -> PreparedCorpus:
    """Read, filter, split and normalise a release (no cache)."""
    if config.layout not in LAYOUTS:
        raise ConfigError(f"data layout must be one of {LAYOUTS}, got {config.layout!r}")
    bar = _progress_bar("reading " + Path(config.path).name) if progress else None
    callback = None
    if bar is not None:
        task = bar.add_task("records", total=None)

        def callback(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

    try:
        if bar is not None:
            bar.start()
        read = _collect_humanml3d if config.layout == "humanml3d" else _collect_kitml
        got = read(config, callback)
    finally:
        if bar is not None:
            bar.stop()
    if not got.ids:
        expected = "a folder in the HumanML3D layout" if config.layout == "humanml3d" else "a KIT-ML release"
        raise DataFormatError(config.path, "", f"no usable motion after filtering (is it {expected}?)")
    splits_by_id, dropped = _split(got, config)
    position = {m: i for i, m in enumerate(got.ids)}
    splits = {name: [position[m] for m in ids] for name, ids in splits_by_id.items()}
    norm = _statistics(config, got, splits["train"])
    vocab = Vocabulary.build(
        (a.split() for i in splits["train"] for a in got.annotations[i]), min_count=config.min_word_count
    )
    return PreparedCorpus(
        motion_ids=got.ids,
        joints=[torch.from_numpy(norm.normalize(j)) for j in got.columns],
        annotations=got.annotations,
        splits=splits,
        vocab=vocab,
        norm=norm,
        meta=got.metas,
        stats=before_after(got.summaries, config.max_duration, config.min_annotations),
        skipped=got.skipped,
        dropped_by_split_lists=dropped,
    )


def _collect_kitml(config: CorpusConfig, callback: Callable[[int, int], None] | None) -> _Collected:
    got = _Collected()
    for record in iter_release(config.path, on_error=config.on_error, skipped=got.skipped, progress=callback):
        summary = MotionSummary.of(record.id, record.motion.duration, record.annotations)
        got.summaries.append(summary)
        if not passes_filter(summary, config.max_duration, config.min_annotations):
            continue
        try:
            columns = _record_columns(record, config)
        except DataFormatError as err:
            if config.on_error == "raise":
                raise
            got.skipped.append(SkippedRecord(record.id, err.file, str(err)))
            continue
        got.add(record.id, columns, record.annotations, record.meta, record.id)
    return got


def _collect_humanml3d(config: CorpusConfig, callback: Callable[[int, int], None] | None) -> _Collected:
    from m2l_l2m.data.humanml3d import feature_width, frame_rate_of, iter_humanml3d

    got = _Collected()
    rate = frame_rate_of(feature_width(config.path), config.frame_rate)
    records = iter_humanml3d(config.path, on_error=config.on_error, skipped=got.skipped, progress=callback,
                             frame_rate=config.frame_rate)  # fmt: skip
    for record in records:
        summary = MotionSummary.of(record.id, record.features.shape[0] / rate, record.annotations)
        got.summaries.append(summary)
        if passes_filter(summary, config.max_duration, config.min_annotations):
            tokens = {normalize(c.text): " ".join(c.tokens) for c in record.captions}
            meta = {"source": record.file, "tokens": tokens}
            got.add(record.id, record.features, record.annotations, meta, record.parent)
    return got


def _statistics(config: CorpusConfig, got: _Collected, train: Sequence[int]) -> NormStats:
    """The training motions' statistics; for the HumanML3D layout its ``Mean.npy``/``Std.npy`` when
    the folder has them, so that z-scores are those every model of the literature reads."""
    if config.layout == "humanml3d":
        from m2l_l2m.data.humanml3d import read_statistics

        stats = read_statistics(config.path, got.columns[0].shape[1])
        if stats is not None:
            return NormStats(mean=stats[0], std=stats[1])
    return NormStats.fit(got.columns[i] for i in train)


def _record_columns(record: Record, config: CorpusConfig) -> np.ndarray:
    """[T, F] float32 of a record's motion: its joints' angles, then the root block with ``root_features``.

    :raises DataFormatError: naming the file and the record when joints or the root trajectory are missing.
    """
    missing = record.motion.missing_joints(config.joints)
    if missing:
        raise DataFormatError(record.mmm_file, f"record {record.id} JointOrder",
                              f"lacks {len(missing)} joint(s): {', '.join(missing)}")  # fmt: skip
    return motion_columns(record.motion, config.joints, config.root_features, source=record.mmm_file,
                          where=f"record {record.id} MotionFrames")  # fmt: skip


def _split(got: _Collected, config: CorpusConfig) -> tuple[dict[str, list[str]], int]:
    """The split, and how many kept motions a published list does not mention. A list names a
    motion by its parent's ID (a HumanML3D caption span goes with its motion); the HumanML3D layout's
    own ``train.txt``/``val.txt``/``test.txt`` are used unless ``split_ids`` names other lists."""
    lists = None
    if config.split_ids is not None:
        lists = read_split_lists(config.split_ids)
    elif config.layout == "humanml3d":
        from m2l_l2m.data.humanml3d import read_splits

        lists = read_splits(config.path)
    if lists is None:
        return _held_out_to_test(split_by_motion(got.ids, config.split_fractions, config.split_seed), got), 0
    named = {m: name for name in SPLITS for m in lists[name]}
    splits: dict[str, list[str]] = {name: [] for name in SPLITS}
    for m in got.ids:
        if got.parents[m] in named:
            splits[named[got.parents[m]]].append(m)
    if not splits["train"]:
        raise ConfigError(f"none of the training IDs in {config.split_ids or config.path} is in {config.path}")
    splits = {name: sorted(ids) for name, ids in splits.items()}
    return splits, len(got.ids) - sum(map(len, splits.values()))


def _held_out_to_test(splits: dict[str, list[str]], got: _Collected) -> dict[str, list[str]]:
    """The synthetic motions whose order of steps is held out (``synthetic.held_out`` in their meta,
    data/synthetic/steps.py) moved from train and val to test: no model trains or selects on them."""
    held = {m for m, meta in zip(got.ids, got.metas) if (meta.get("synthetic") or {}).get("held_out")}
    if not held:
        return splits
    return {"train": [m for m in splits["train"] if m not in held], "val": [m for m in splits["val"] if m not in held],
            "test": sorted({*splits["test"], *held})}  # fmt: skip


def _save(corpus: PreparedCorpus, path: Path) -> None:
    lengths = [int(j.shape[0]) for j in corpus.joints]
    payload = {
        "motion_ids": corpus.motion_ids,
        "joints": torch.cat(corpus.joints) if corpus.joints else torch.zeros(0),
        "lengths": lengths,
        "annotations": corpus.annotations,
        "splits": corpus.splits,
        "vocab": corpus.vocab.words,
        "norm": corpus.norm.to_dict(),
        "meta": json.dumps(corpus.meta),
        "stats": corpus.stats,
        "skipped": [dataclasses.asdict(s) for s in corpus.skipped],
        "dropped_by_split_lists": corpus.dropped_by_split_lists,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    torch.save(payload, tmp)
    digest = _digest_file(path).with_suffix(f".tmp{os.getpid()}")
    digest.write_text(_sha256(tmp) + "\n")
    # atomic: a killed run never leaves half a cache behind; the checksum goes second, so a cache
    # file without its matching checksum is never trusted
    os.replace(tmp, path)
    os.replace(digest, _digest_file(path))


def _load(path: Path) -> PreparedCorpus:
    payload = torch.load(path, weights_only=True)
    joints = list(torch.split(payload["joints"], payload["lengths"])) if payload["lengths"] else []
    return PreparedCorpus(
        motion_ids=payload["motion_ids"],
        joints=joints,
        annotations=payload["annotations"],
        splits=payload["splits"],
        vocab=Vocabulary(payload["vocab"]),
        norm=NormStats.from_dict(payload["norm"]),
        meta=json.loads(payload["meta"]),
        stats=payload["stats"],
        skipped=[SkippedRecord(**s) for s in payload["skipped"]],
        dropped_by_split_lists=payload["dropped_by_split_lists"],
    )


def _progress_bar(description: str):  # noqa: ANN202 - rich is imported lazily
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn(description), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(), transient=True)
