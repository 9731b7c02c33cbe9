"""Write a KIT-ML release (or the synthetic corpus) in the HumanML3D layout of Guo et al.

Each motion's 44 joint angles and root trajectory go through the project's forward kinematics
(:mod:`m2l_l2m.data.kinematics`) to 21 joints in KIT-ML's order (:data:`KIT_SKELETON`), re-sampled
from 100 Hz to 12.5 Hz, y up, then to Guo's 251-d feature vector
(:mod:`m2l_l2m.data.humanml3d_features`), in one of two conventions (:data:`UNITS`):

- ``kit`` (the default): the published KIT-ML files' units, millimetres of the MMM reference body,
  1 m tall (each motion on its subject's height, then divided by it; Guo et al. retarget every
  motion to one skeleton too), and Guo's KIT-ML contact threshold;
- ``physical``: millimetres of a 1.75 m body, contacts below 0.894 m/s.

Where this differs from their processing: the joint rotations come from the forward kinematics, not
from their inverse kinematics; the captions' tokens carry no part of speech (every word is tagged
``OTHER``; no tagger is installed here).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from m2l_l2m.data.humanml3d import FEATURES_DIR, TEXTS_DIR, Caption
from m2l_l2m.data.humanml3d_features import (
    KIT_PHYSICAL_SKELETON,
    KIT_SKELETON,
    Skeleton,
    canonical_positions,
    group_std,
    motion_features,
)
from m2l_l2m.data.kitml import OnError, Record, SkippedRecord, iter_release
from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.data.split import SPLITS, split_by_motion
from m2l_l2m.data.text import normalize
from m2l_l2m.errors import UsageError

KIT_POINTS = (
    "pelvis", "abdomen", "chest", "lower_neck", "head_top", "right_shoulder", "right_elbow", "right_wrist",
    "left_shoulder", "left_elbow", "left_wrist", "right_hip", "right_knee", "right_ankle", "right_midfoot",
    "right_toe_tip", "left_hip", "left_knee", "left_ankle", "left_midfoot", "left_toe_tip",
)  # fmt: skip
"""The stick figure's points that stand for KIT-ML's 21 joints, in :data:`KIT_SKELETON` order."""

Z_UP_TO_Y_UP = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
"""The project's body frame (x right, y forward, z up) to Guo's (x left, y up, z forward): a rotation."""

JOINTS_DIR = "new_joints"

UNITS: dict[str, Skeleton] = {"kit": KIT_SKELETON, "physical": KIT_PHYSICAL_SKELETON}
"""The export's conventions and the skeleton (contact threshold) of each."""


@dataclass
class ExportSummary:
    """What an export wrote: motions per split, and what it passed over."""

    out: Path
    splits: dict[str, int]
    skipped: list[SkippedRecord] = field(default_factory=list)
    without_captions: int = 0

    @property
    def motions(self) -> int:
        return sum(self.splits.values())


def kit_joints(
    motion: MMMMotion, frame_rate: float = KIT_SKELETON.frame_rate, units: str = "kit"
) -> tuple[np.ndarray, np.ndarray]:
    """A motion's 21 KIT-ML joints at ``frame_rate``: ([T, 21, 3] millimetres in ``units``, y up,
    canonical; [T, 21, 3, 3] world rotations in the same axes).

    :param units: ``kit``: the body on the subject's height (its MMM file's, else the default), then
        scaled to the 1 m reference body; ``physical``: a 1.75 m body, the recorded root path.
    """
    from m2l_l2m.data.kinematics import DEFAULT_HEIGHT_M, POINT_INDEX, forward_kinematics_frames

    _check_units(units)

    times = np.arange(0.0, motion.duration + 1e-9, 1.0 / frame_rate) + float(motion.timesteps[0])
    rows = np.clip(np.searchsorted(motion.timesteps, times - 1e-9), 0, motion.num_frames - 1)
    root_pos = None if motion.root_position is None else motion.root_position[rows]
    root_rot = None if motion.root_rotation is None else motion.root_rotation[rows]
    height = (motion.height or DEFAULT_HEIGHT_M) if units == "kit" else None
    points, frames = forward_kinematics_frames(motion.joint_angles[rows], motion.joint_names, root_pos, root_rot,
                                               height)  # fmt: skip
    keep = [POINT_INDEX[name] for name in KIT_POINTS]
    millimetres = 1000.0 / height if height else 1000.0  # per metre: of the 1 m reference body, or physical
    positions = points[:, keep] @ Z_UP_TO_Y_UP.T * millimetres
    rotations = Z_UP_TO_Y_UP @ frames[:, keep] @ Z_UP_TO_Y_UP.T
    return canonical_positions(positions, UNITS[units]), rotations


def _check_units(units: str) -> None:
    if units not in UNITS:
        raise UsageError(f"units must be one of {', '.join(UNITS)}, got {units!r}")


def caption_line(text: str) -> str:
    """An annotation as a ``texts/<id>.txt`` line covering the whole motion."""
    words = normalize(text).split()
    return Caption(" ".join(text.split()), tuple(f"{w}/OTHER" for w in words)).line()


def _write_record(record: Record, out: Path, units: str) -> np.ndarray:
    positions, rotations = kit_joints(record.motion, units=units)
    features = motion_features(positions, rotations, UNITS[units])
    np.save(out / JOINTS_DIR / f"{record.id}.npy", positions.astype(np.float32))
    np.save(out / FEATURES_DIR / f"{record.id}.npy", features)
    lines = [caption_line(a) for a in record.annotations]
    (out / TEXTS_DIR / f"{record.id}.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return features


def export_humanml3d(
    release: str | Path,
    out: str | Path,
    on_error: OnError = "raise",
    split_fractions: Sequence[float] = (0.8, 0.1, 0.1),
    split_seed: int = 0,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    units: str = "kit",
) -> ExportSummary:
    """Write ``release`` to ``out`` in the HumanML3D layout: ``new_joints/``, ``new_joint_vecs/``,
    ``texts/``, ``train.txt``/``val.txt``/``test.txt``/``all.txt`` (the seeded split by motion), and
    ``Mean.npy``/``Std.npy`` of the training features (Guo's block-wise standard deviations).

    Motions without an annotation are passed over (counted), as Guo's loader passes them over.
    ``units``: :data:`UNITS` (``kit``, the published KIT-ML files', by default).

    :raises FileExistsError: when ``out`` is a non-empty folder and not ``force``.
    :raises DataFormatError: at the first bad record under ``on_error="raise"``.
    """
    _check_units(units)
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not force:
            raise FileExistsError(f"{out} is not empty (force=True, or --force, overwrites it)")
        shutil.rmtree(out)
    for sub in (JOINTS_DIR, FEATURES_DIR, TEXTS_DIR):
        (out / sub).mkdir(parents=True, exist_ok=True)
    skipped: list[SkippedRecord] = []
    features: dict[str, np.ndarray] = {}
    without = 0
    for record in iter_release(release, on_error=on_error, skipped=skipped, progress=progress):
        if not record.annotations:
            without += 1
            continue
        features[record.id] = _write_record(record, out, units)
    if not features:
        raise UsageError(f"{release}: no motion with an annotation to export")
    splits = split_by_motion(sorted(features), split_fractions, split_seed)
    for name in SPLITS:
        (out / f"{name}.txt").write_text("".join(f"{i}\n" for i in splits[name]))
    (out / "all.txt").write_text("".join(f"{i}\n" for i in sorted(features)))
    train = np.concatenate([features[i] for i in splits["train"] or sorted(features)])
    np.save(out / "Mean.npy", train.mean(0).astype(np.float32))
    np.save(out / "Std.npy", np.maximum(group_std(train.std(0), KIT_SKELETON.joints), 1e-4).astype(np.float32))
    return ExportSummary(out, {name: len(splits[name]) for name in SPLITS}, skipped, without)
