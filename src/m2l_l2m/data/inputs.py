"""Motions a user gives to a trained model: one MMM file, or every motion of a KIT-ML release (folder
or zip, annotated or not), and their preprocessing into the model's input exactly as in training."""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.kitml import MAX_FILE_BYTES, PART_SUFFIXES, OnError, ReleaseSource, SkippedRecord
from m2l_l2m.data.mmm import MMMMotion, parse_mmm
from m2l_l2m.data.motion import NormStats, downsample
from m2l_l2m.data.root import MotionLayout, motion_columns
from m2l_l2m.errors import UsageError

MAX_MMM_BYTES = MAX_FILE_BYTES["mmm"]
"""The largest MMM file read (KIT-ML's longest motions are a few MB); larger ones are refused unread."""
RECORDED_RATE_HZ = 100.0


@dataclass
class MotionInput:
    """One motion to describe.

    :ivar id: the release's motion ID, or the file name without ``_mmm.xml`` / ``.xml``.
    :ivar file: where it was read from, as errors name it.
    :ivar annotations: the release's annotations of it, or None where it has none (or unreadable ones).
    """

    id: str
    file: str
    motion: MMMMotion
    annotations: list[str] | None = None


def _file_id(path: Path) -> str:
    name = path.name
    for suffix in (PART_SUFFIXES["mmm"], ".xml"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


def read_motion_file(path: str | Path) -> MotionInput:
    """One MMM file.

    :raises FileNotFoundError: when it does not exist.
    :raises DataFormatError: naming the file, for anything unreadable (too large, not MMM XML, ...).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"motion file not found: {path}")
    size = path.stat().st_size
    if size > MAX_MMM_BYTES:
        raise DataFormatError(
            str(path), "", f"file of {size / 2**20:.0f} MiB is larger than the {MAX_MMM_BYTES // 2**20} MiB limit"
        )
    return MotionInput(_file_id(path), str(path), parse_mmm(path.read_bytes(), source=str(path)))


def _annotations(source: ReleaseSource, motion_id: str) -> list[str] | None:
    name = motion_id + PART_SUFFIXES["annotations"]
    try:
        value = json.loads(source.read(name).decode("utf-8"))
    except (KeyError, UnicodeDecodeError, ValueError, RecursionError):  # DataFormatError is a ValueError
        return None
    return value if isinstance(value, list) and all(isinstance(a, str) for a in value) else None


def iter_motion_inputs(
    path: str | Path,
    ids: Sequence[str] | None = None,
    on_error: OnError = "raise",
    skipped: list[SkippedRecord] | None = None,
) -> Iterator[MotionInput]:
    """The motions of an MMM file, or of a release folder or zip (every ``<id>_mmm.xml``, in ID order).

    :param ids: only these motion IDs of a release; an ID it lacks is an error.
    :param on_error: ``"skip"`` appends a broken motion to ``skipped`` and goes on.
    :raises DataFormatError: for a broken motion with ``on_error="raise"``, naming file and problem.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such motion file or release: {path}")
    if path.is_file() and path.suffix.lower() == ".xml":
        if ids:
            raise UsageError("--id selects motions of a release folder or zip, not of one MMM file")
        yield read_motion_file(path)
        return
    with ReleaseSource(path) as source:
        available = sorted(source.parts_by_id().items())
        with_motion = [m for m, parts in available if "mmm" in parts]
        if ids:
            missing = sorted(set(ids) - set(with_motion))
            if missing:
                raise UsageError(f"{path} has no motion {', '.join(missing)} (it has {len(with_motion)} motions)")
            with_motion = [m for m in with_motion if m in set(ids)]
        if not with_motion:
            raise DataFormatError(str(path), "", "no <id>_mmm.xml motion files in it")
        for motion_id in with_motion:
            name = motion_id + PART_SUFFIXES["mmm"]
            file = source.describe(name)
            try:
                motion = parse_mmm(source.read(name), source=file)
            except DataFormatError as err:
                if on_error == "raise":
                    raise
                if skipped is not None:
                    skipped.append(SkippedRecord(motion_id, err.file, str(err)))
                continue
            yield MotionInput(motion_id, file, motion, _annotations(source, motion_id))


def checkpoint_downsampling(data_config: dict) -> tuple[int, int]:
    """(factor, offset) of the down-sampling a checkpoint's model reads at inference, from the data
    config it carries (``data_state["data_config"]``): its ``downsample_factor`` and ``eval_offset``."""
    return int(data_config.get("downsample_factor", 10)), int(data_config.get("eval_offset", 0))


def model_input(item: MotionInput, layout: MotionLayout, norm: NormStats, factor: int, offset: int) -> np.ndarray:
    """[T', F] float32 z-scores of the layout's columns (the named joints, then the root block when
    the model reads one), down-sampled as in training (frames ``offset, offset + factor, ...`` of a
    100 Hz motion; another frame rate is sampled at the same instants, the nearest frame to each).

    :raises DataFormatError: naming the file when it lacks joints the model reads, or the root
        trajectory a model trained with ``data.root_features=true`` reads.
    """
    missing = item.motion.missing_joints(layout.joints)
    if missing:
        raise DataFormatError(
            item.file, "JointOrder", f"lacks {len(missing)} joint(s) the model reads: {', '.join(missing)}"
        )
    columns = motion_columns(item.motion, layout.joints, layout.has_root, source=item.file)
    rate = item.motion.frame_rate
    if abs(rate - RECORDED_RATE_HZ) < 0.5:
        sampled = downsample(columns, factor, offset)
    else:
        instants = np.arange(offset / RECORDED_RATE_HZ, item.motion.duration, factor / RECORDED_RATE_HZ)
        sampled = columns[np.minimum(np.round(instants * rate).astype(int), len(columns) - 1)]
    return norm.normalize(sampled)


def checkpoint_model_input(item: MotionInput, data_state: dict, norm: NormStats) -> np.ndarray:
    """:func:`model_input` as the checkpoint with ``data_state`` (its columns and down-sampling) reads it."""
    return model_input(item, MotionLayout.of(data_state), norm, *checkpoint_downsampling(data_state["data_config"]))
