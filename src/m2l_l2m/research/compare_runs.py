"""Did a change leave every figure of a `make train` as it was? Two run folders compared to the
last digit: every JSON file's values (timings and the run folders' own paths left out) and every
markdown table.

    python -m m2l_l2m.research.compare_runs outputs/make_train/<before> outputs/make_train/<after>

Prints one line per file that differs, with its first differences, and returns 1 if any does.
"""

from __future__ import annotations

import difflib
import json
import re
from pathlib import Path
from typing import Any

TIMING_KEYS = frozenset({"seconds", "elapsed", "time", "duration_s", "wall_s"})
SKIPPED_PARTS = ("wandb", ".hydra", "logs")
_RUN_PATH = re.compile(r"\S*make_train/[0-9_-]+")


def without_run_paths(value: Any) -> Any:
    """``value`` with timing keys dropped and every ``.../make_train/<date>`` path written ``RUN``."""
    if isinstance(value, dict):
        return {k: without_run_paths(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [without_run_paths(v) for v in value]
    if isinstance(value, str):
        return _RUN_PATH.sub("RUN", value)
    return value


def differences(before: Any, after: Any, where: str = "") -> list[str]:
    """``where: before vs after`` for every leaf that differs between two JSON values."""
    if type(before) is not type(after):
        return [f"{where}: {before!r} vs {after!r}"]
    if isinstance(before, dict):
        out = []
        for key in sorted(set(before) | set(after)):
            if key not in before or key not in after:
                out.append(f"{where}.{key}: only in {'after' if key in after else 'before'}")
            else:
                out += differences(before[key], after[key], f"{where}.{key}")
        return out
    if isinstance(before, list):
        if len(before) != len(after):
            return [f"{where}: {len(before)} items vs {len(after)}"]
        return [d for i, (a, b) in enumerate(zip(before, after)) for d in differences(a, b, f"{where}[{i}]")]
    return [] if before == after else [f"{where}: {before!r} vs {after!r}"]


def compare_runs(before: Path, after: Path) -> dict[str, list[str]]:
    """{file relative to the run folder: its differences} for the JSON and markdown files of
    ``before`` that differ in ``after`` (a file missing there: ``["missing"]``)."""
    found: dict[str, list[str]] = {}
    for path in sorted([*before.rglob("*.json"), *before.rglob("*.md")]):
        rel = path.relative_to(before)
        if any(part in SKIPPED_PARTS for part in rel.parts):
            continue
        other = after / rel
        if not other.is_file():
            found[str(rel)] = ["missing"]
            continue
        if path.suffix == ".json":
            diff = differences(*(without_run_paths(json.loads(p.read_text())) for p in (path, other)))
        else:
            lines = [_RUN_PATH.sub("RUN", p.read_text()).splitlines() for p in (path, other)]
            diff = [d for d in difflib.unified_diff(*lines, lineterm="", n=0) if d[:1] in "+-"][2:]
        if diff:
            found[str(rel)] = diff
    return found


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.compare_runs BEFORE_RUN AFTER_RUN", (2, 2))
    if args is None:
        return 2
    before, after = (Path(p) for p in args.positional)
    found = compare_runs(before, after)
    for rel, diff in found.items():
        print(f"{rel}: {len(diff)} differences, e.g. {'; '.join(diff[:3])}")
    print("every figure the same" if not found else f"{len(found)} files differ")
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
