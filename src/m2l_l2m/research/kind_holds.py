"""Where do the generated motions' holds come from? Per kind of one action of a split, the still
runs inside the recorded motions, inside their tokenizer reconstructions (encoded to codes and
decoded again: what the codes say) and inside the token model's rank-1 motions of their sentences:
the still frames inside a motion (touching neither end), its longest still run and the share of
motions with a run as long as the step reader's shortest step. Where the reconstructions hold as
long as the recordings and the generated motions hold longer, the token model writes the hold;
where the reconstructions hold longer too, the codes do.

    python -m m2l_l2m.research.kind_holds L2M_TOKENS_RUN [SPLIT] [KEY=VALUE ...]

A frame is still as :mod:`m2l_l2m.research.step_joins` reads it (speed below the 90th percentile
of the split's recordings' first 3 frames). ``KEY=VALUE``: the token model's generation settings.
Synthetic corpus only (the kinds are the generator's).
"""

from __future__ import annotations

import json
from collections import defaultdict
from typing import Any

import numpy as np
import torch

from m2l_l2m.research.step_joins import frame_speed, inner_still_runs, still_threshold

SIDES = ("recorded", "rebuilt", "generated")


def motion_holds(motion: np.ndarray, threshold: float) -> tuple[int, int]:
    """One motion [T, F] -> (its frames in still runs touching neither end, its longest such run)."""
    spans = inner_still_runs(frame_speed(motion), threshold)
    return sum(b - a for a, b in spans), max((b - a for a, b in spans), default=0)


def hold_rows(holds: dict[str, dict[str, list[tuple[int, int]]]], min_run: int) -> list[dict[str, Any]]:
    """``{side: {kind: [motion_holds(...)]}}`` -> one row per kind (most recorded motions first):
    ``{"kind", "n", "<side>": {"still", "longest", "readable"}}``, the means of the still frames and
    of the longest run and the share of motions whose longest run is at least ``min_run`` frames."""

    def mine(side: str, kind: str) -> list[tuple[int, int]]:
        return holds.get(side, {}).get(kind, [])

    kinds = sorted({k for side in holds.values() for k in side}, key=lambda k: (-len(mine("recorded", k)), k))
    rows = []
    for kind in kinds:
        row: dict[str, Any] = {"kind": kind, "n": len(mine("recorded", kind))}
        for side in SIDES:
            pairs = np.array(mine(side, kind), dtype=float).reshape(-1, 2)
            row[side] = {
                "still": round(float(pairs[:, 0].mean()), 2),
                "longest": round(float(pairs[:, 1].mean()), 2),
                "readable": round(float(np.mean(pairs[:, 1] >= min_run)), 3),
            } if len(pairs) else None  # fmt: skip
        rows.append(row)
    return rows


def kind_holds(run: str, split: str = "test", settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"split", "threshold", "min_run", "rows": hold_rows(...)}`` for the motions of one action of
    ``split`` of a token model's corpus, its rank-1 motions generated with ``settings``."""
    from m2l_l2m.evaluation.kind_judging import is_one_action, train_step_reader
    from m2l_l2m.research.runs import load_run, run_tokenizer

    module, dm = load_run(run)
    if not hasattr(module, "generate") or not hasattr(module, "tokenizer"):
        raise ValueError(f"{run}: kind_holds needs a token model's run (its tokenizer and its generator)")
    if settings:
        module.configure_generation(**settings)
    tokenizer, min_run = run_tokenizer(module), train_step_reader(dm).min_run
    kind_of = {m: meta["synthetic"]["kind"] for m, meta in zip(dm.corpus.motion_ids, dm.corpus.meta)}
    recordings: list[np.ndarray] = []
    motions: list[tuple[str, str, np.ndarray]] = []  # (side, kind, motion [T, F]) of one action

    def add(side: str, motion_ids: list[str], frames: torch.Tensor, lengths: torch.Tensor) -> None:
        for i, motion_id in enumerate(motion_ids):
            motion = frames[i, : max(int(lengths[i]), 1)].cpu().numpy()
            if side == "recorded":
                recordings.append(motion)
            if is_one_action(kind_of[motion_id]):
                motions.append((side, kind_of[motion_id], motion))

    with torch.no_grad():
        for batch in dm.eval_dataloader(split, "motions", shard=False):
            frames, lengths = batch.motion[..., :-1], batch.motion_lengths
            tokens = tokenizer.encode(frames, lengths)
            add("recorded", batch.motion_ids, frames, lengths)
            add("rebuilt", batch.motion_ids, tokenizer.decode(tokens), tokens.counts * tokenizer.cfg.stride)
        for batch in dm.eval_dataloader(split, "annotations", shard=False):
            result = module.generate(batch.words, batch.word_lengths)
            add("generated", batch.motion_ids, result.frames[:, 0, :, :-1], result.lengths[:, 0])
    threshold = still_threshold(recordings)  # every recording of the split starts standing
    holds: dict[str, dict[str, list]] = {side: defaultdict(list) for side in SIDES}
    for side, kind, motion in motions:
        holds[side][kind].append(motion_holds(motion, threshold))
    return {"split": split, "threshold": round(threshold, 5), "min_run": min_run, "rows": hold_rows(holds, min_run)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.kind_holds L2M_TOKENS_RUN [SPLIT] [KEY=VALUE ...]"
    args = parse_arguments(argv, usage, (1, 2), settings=True)
    if args is None:
        return 2
    result = kind_holds(*args.positional, settings=args.settings)
    print(f"{result['split']}: still frames inside a motion / its longest still run / the share with a run of "
          f">= {result['min_run']} frames (threshold {result['threshold']})")  # fmt: skip
    print("| kind | n | recorded | reconstructed | generated |\n|---|---:|---:|---:|---:|")
    for r in result["rows"]:
        cells = [" / ".join(str(r[s][k]) for k in ("still", "longest", "readable")) if r[s] else "" for s in SIDES]
        print(f"| {r['kind']} | {r['n']} | " + " | ".join(cells) + " |")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
