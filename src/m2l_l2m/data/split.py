"""Train/validation/test split by motion: a motion and all its annotations land in one split."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from m2l_l2m.errors import ConfigError, UsageError

SPLITS = ("train", "val", "test")


def split_by_motion(
    motion_ids: Sequence[str], fractions: Sequence[float] = (0.8, 0.1, 0.1), seed: int = 0
) -> dict[str, list[str]]:
    """Seeded split of motion IDs into ``train``, ``val`` and ``test``.

    Each ID is ranked by a hash of (seed, ID), and the ranking is cut at the fractions. The result is
    independent of the order of ``motion_ids``, and adding or removing a few motions moves few others.
    Each split of a corpus with at least three motions gets at least one.
    """
    if len(fractions) != 3 or any(f < 0 for f in fractions) or abs(sum(fractions) - 1.0) > 1e-6:
        raise ConfigError(f"fractions must be three non-negative numbers summing to 1, got {list(fractions)}")
    if len(set(motion_ids)) != len(motion_ids):
        raise UsageError("motion IDs must be unique")
    ranked = sorted(motion_ids, key=lambda i: hashlib.sha256(f"{seed}:{i}".encode()).hexdigest())
    n = len(ranked)
    n_val = round(n * fractions[1])
    n_test = round(n * fractions[2])
    if n >= 3:
        n_val = max(n_val, 1) if fractions[1] > 0 else 0
        n_test = max(n_test, 1) if fractions[2] > 0 else 0
    n_train = n - n_val - n_test
    return {
        "train": sorted(ranked[:n_train]),
        "val": sorted(ranked[n_train : n_train + n_val]),
        "test": sorted(ranked[n_train + n_val :]),
    }


def read_split_lists(folder: str | Path) -> dict[str, list[str]]:
    """A published split: files ``train``, ``val``, ``test`` (``.txt`` optional), one ID a line."""
    folder = Path(folder)
    out: dict[str, list[str]] = {}
    for name in SPLITS:
        candidates = [folder / name, folder / f"{name}.txt"]
        path = next((p for p in candidates if p.is_file()), None)
        if path is None:
            raise FileNotFoundError(f"split list {name!r} not found in {folder} (tried {name}, {name}.txt)")
        out[name] = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    seen: dict[str, str] = {}
    for name, ids in out.items():
        for i in ids:
            if i in seen:
                raise UsageError(f"{folder}: motion {i} is listed in both {seen[i]} and {name}")
            seen[i] = name
    return out
