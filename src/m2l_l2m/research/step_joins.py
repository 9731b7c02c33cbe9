"""Where two steps meet, does the generated motion stand still longer than the recordings do, and
what does the step reader call the standing? Which kinds' steps stand still, against their
recordings? For each sentence of a motion of several steps of a
split: the rank-1 generated motion and the recording, their still frames inside the motion (not
touching either end), and the step reader's labels there; of both, the share within
:data:`JOIN_WINDOW` frames of a join (where the generator joined two steps' motions,
``SampledBeamResult.joins``; where a recorded step begins).

    python -m m2l_l2m.research.step_joins L2M_RUN [SPLIT] [KEY=VALUE ...]

A frame is still when its speed (the largest |change| of a z-scored feature to the next frame,
averaged over 3 frames, as the token model's ``generation.step_still`` reads it) is below the 90th
percentile of the recordings' speed over their first 3 frames (every recording of the split starts
standing). ``KEY=VALUE``: the generation's settings (``step_rests=keep``, ``step_still=0.05``, ...).
"""

from __future__ import annotations

import json
from collections import Counter
from typing import Any

import numpy as np

STILL_QUANTILE = 0.9
"""The share of the recordings' first frames whose speed counts as still."""


def frame_speed(motion: np.ndarray) -> np.ndarray:
    """[T, F] z-scored frames -> [T] speeds (:func:`m2l_l2m.decoding.step_composition.frame_speed`)."""
    import torch

    from m2l_l2m.decoding.step_composition import frame_speed as speed

    return speed(torch.as_tensor(np.asarray(motion, dtype=np.float64))).numpy()


def still_threshold(recordings: list[np.ndarray], quantile: float = STILL_QUANTILE) -> float:
    """The speed below which a frame is still: the ``quantile`` of the recordings' first 3 frames'
    speeds (a recording starts standing).

    :raises ValueError: without recordings."""
    if not recordings:
        raise ValueError("the still threshold needs at least one recording")
    return float(np.quantile(np.concatenate([frame_speed(m)[:3] for m in recordings]), quantile))


def inner_still_runs(speed: np.ndarray, threshold: float) -> list[tuple[int, int]]:
    """(start, end) frame spans of the still runs (speed < ``threshold``) that touch neither end
    of the motion (:func:`m2l_l2m.decoding.step_composition.still_runs`)."""
    import torch

    from m2l_l2m.decoding.step_composition import still_runs

    return still_runs(torch.as_tensor(np.asarray(speed, dtype=np.float64)), threshold)


JOIN_WINDOW = 5
"""Frames either side of a join (0.5 s) that count as at it."""


def join_report(motion: np.ndarray, labels: list[str], named: list[str], threshold: float,
                joins: list[int], window: int = JOIN_WINDOW) -> dict[str, Any]:  # fmt: skip
    """One motion's inner stillness: its inner still runs' frames (those within ``window`` frames
    of one of its ``joins``, the frames where a step begins, and the others), its longest run, and
    the step reader's ``labels`` (one per frame) there that name none of the sentence's ``named``."""
    spans = inner_still_runs(frame_speed(motion), threshold)
    still = {t for a, b in spans for t in range(a, b)}
    near = {t for j in joins for t in range(j - window, j + window + 1) if 0 <= t < len(labels)}
    unnamed = {t for t, label in enumerate(labels) if label not in named}
    return {
        "still_frames": len(still),
        "still_at_joins": len(still & near),
        "longest": max((b - a for a, b in spans), default=0),
        "foreign_in_still": dict(Counter(labels[t] for t in still if labels[t] not in named)),
        "unnamed_frames": len(unnamed),
        "unnamed_in_still": len(unnamed & still),
        "unnamed_at_joins": len(unnamed & near),
    }


def summarise(reports: list[dict[str, Any]], min_run: int) -> dict[str, Any]:
    """The means of :func:`join_report`'s counts over motions, the share with an inner still run
    of at least ``min_run`` frames (long enough for the step reader to read it as a step), the
    shares of the frames labelled with an unnamed kind that lie in still runs and near a join, and
    the unnamed kinds read in still runs, most frequent first."""
    if not reports:
        return {"n": 0}
    foreign: Counter = Counter()
    for r in reports:
        foreign.update(r["foreign_in_still"])
    unnamed = sum(r["unnamed_frames"] for r in reports)

    def mean(key: str) -> float:
        return round(float(np.mean([r[key] for r in reports])), 2)

    def of_unnamed(key: str) -> float | None:
        return round(sum(r[key] for r in reports) / unnamed, 4) if unnamed else None

    return {
        "n": len(reports),
        "still_frames": mean("still_frames"),
        "still_at_joins": mean("still_at_joins"),
        "longest": mean("longest"),
        "with_a_readable_stand": round(float(np.mean([r["longest"] >= min_run for r in reports])), 4),
        "unnamed_frames": round(unnamed / len(reports), 2),
        "unnamed_share_in_still": of_unnamed("unnamed_in_still"),
        "unnamed_share_at_joins": of_unnamed("unnamed_at_joins"),
        "unnamed_kinds_in_still": dict(foreign.most_common(5)),
    }


def step_stillness(motion: np.ndarray, kinds: list[str], begins: list[int], threshold: float) -> list[dict[str, Any]]:
    """Per step of a motion [T, F] (``kinds`` in order, the steps after the first beginning at the
    frames ``begins``): its kind, its frames, its frames in the motion's inner still runs
    (:func:`inner_still_runs`) and the longest part of one run inside it; [] when ``begins`` does not
    give one start per step after the first."""
    if len(begins) != len(kinds) - 1:
        return []
    spans = inner_still_runs(frame_speed(motion), threshold)
    edges = [0, *begins, len(motion)]
    rows = []
    for kind, start, end in zip(kinds, edges[:-1], edges[1:], strict=True):
        inside = [max(0, min(b, end) - max(a, start)) for a, b in spans]
        rows.append({"kind": kind, "frames": end - start, "still": sum(inside), "longest": max(inside, default=0)})
    return rows


def stillness_by_kind(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """:func:`step_stillness`'s rows of many motions -> per kind (most steps first) its steps, the
    share of its frames that stand still and the mean longest still run inside one of its steps."""
    kinds = Counter(r["kind"] for r in rows)
    out = {}
    for kind, steps in kinds.most_common():
        mine = [r for r in rows if r["kind"] == kind]
        frames = sum(r["frames"] for r in mine)
        out[kind] = {
            "steps": steps,
            "still_share": round(sum(r["still"] for r in mine) / frames, 4) if frames else None,
            "longest": round(float(np.mean([r["longest"] for r in mine])), 2),
        }
    return out


def step_joins(run: str, split: str = "test", settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"split", "threshold", "by_kind", "seen"|"held_out": {"generated"|"recorded":
    summarise(...)}}``: the generated motions' joins where the generator joined one motion per step,
    the recordings' at their true step boundaries; ``by_kind``: how much of each kind's steps stands
    still, generated (a step per named step, where the generator wrote one motion per clause) and
    recorded (:func:`stillness_by_kind`)."""
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.research.runs import load_generator
    from m2l_l2m.research.step_generation import step_generations

    module, dm = load_generator(run)
    if settings:
        module.configure_generation(**settings)
    reader = train_step_reader(dm)
    items = [
        (g, g.frames[0, : max(int(g.lengths[0]), 1), :-1].cpu().numpy()) for g in step_generations(module, dm, split)
    ]
    threshold = still_threshold([g.sentence.recorded for g, _ in items])
    out: dict[str, Any] = {"split": split, "threshold": round(threshold, 5)}
    steps: dict[str, list] = {"generated": [], "recorded": []}
    for g, generated in items:
        steps["generated"] += step_stillness(generated, g.sentence.named, g.joins, threshold)
        steps["recorded"] += step_stillness(g.sentence.recorded, g.kinds, g.boundaries, threshold)
    out["by_kind"] = {name: stillness_by_kind(rows) for name, rows in steps.items()}
    for group, held_out in (("seen", False), ("held_out", True)):
        chosen = [(g, m) for g, m in items if g.sentence.held_out == held_out]
        reports: dict[str, list] = {"generated": [], "recorded": []}
        for g, generated in chosen:
            for name, motion, joins in (
                ("generated", generated, g.joins),
                ("recorded", g.sentence.recorded, g.boundaries),
            ):
                reports[name].append(
                    join_report(motion, reader.frame_kinds(motion), g.sentence.named, threshold, joins)
                )
        out[group] = {name: summarise(rows, reader.min_run) for name, rows in reports.items()}
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.step_joins L2M_RUN [SPLIT] [KEY=VALUE ...]"
    args = parse_arguments(argv, usage, (1, 2), settings=True)
    if args is None:
        return 2
    print(json.dumps(step_joins(*args.positional, settings=args.settings), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
