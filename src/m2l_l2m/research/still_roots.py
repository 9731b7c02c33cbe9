"""Does a token run hold still the roots that its recordings hold still, and move the others? Per
kind the share of rank-1 motions whose root block never leaves its mean, beside the recordings'
share, and how much the joints and the root move, generated against recorded.

    python -m m2l_l2m.research.still_roots <l2m_tokens run> [split]

A still root is :func:`~m2l_l2m.models.tokenizer.root_moves`'s (the test the tokenizer's root gate
is trained on); the movement is the mean |frame difference| over the joint angles and over the root
block (z units per 10 Hz step). A gate that held a walk's root would show as a walk with a still
share above the recordings'; a model that writes a kind too slowly with its root right shows a low
joints ratio beside a root ratio near 1. Synthetic corpus only (the kinds are the generator's).
"""

from __future__ import annotations

import sys
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

import numpy as np
import torch


def motion_records(frames: torch.Tensor, lengths: torch.Tensor, joints: int) -> list[dict[str, Any]]:
    """Frames [B, T, F] (no active flag; the root block after the first ``joints`` columns) with [B]
    lengths -> per motion ``{"still": bool, "joints": float, "root": float}``: whether its root is
    still, and the mean |frame difference| of its joints and of its root block."""
    from m2l_l2m.models.tokenizer import root_moves

    columns = frames.shape[-1] - joints
    if columns < 1:
        raise ValueError(f"frames of {frames.shape[-1]} features have no root block after {joints} joints")
    moving = root_moves(frames, lengths, columns).tolist()
    records = []
    for i, n in enumerate(lengths.tolist()):
        steps = frames[i, :n].diff(dim=0).abs().double()
        records.append({"still": not moving[i], "joints": float(steps[:, :joints].mean()) if n > 1 else 0.0,
                        "root": float(steps[:, joints:].mean()) if n > 1 else 0.0})  # fmt: skip
    return records


def pair_by_kind(
    generated: Iterable[tuple[str, dict[str, Any]]], recorded: Iterable[tuple[str, dict[str, Any]]]
) -> list[tuple[str, list[dict[str, Any]], list[dict[str, Any]]]]:
    """(kind, record) pairs of generated and of recorded motions -> (kind, generated records,
    recorded records) per kind that either side has, sorted by kind."""
    sides: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: {"generated": [], "recorded": []})
    for side, pairs in (("generated", generated), ("recorded", recorded)):
        for kind, record in pairs:
            sides[kind][side].append(record)
    return [(kind, by["generated"], by["recorded"]) for kind, by in sorted(sides.items())]


def still_table(generated: Iterable[tuple[str, dict[str, Any]]], recorded: Iterable[tuple[str, dict[str, Any]]]
                ) -> list[dict[str, Any]]:  # fmt: skip
    """(kind, :func:`motion_records` record) pairs of generated and of recorded motions -> one row
    per kind, sorted: ``n_generated``, ``n_recorded``, ``generated_still``, ``recorded_still`` (shares
    of still roots), ``joints_ratio`` and ``root_ratio`` (mean movement generated / recorded; None
    where the recordings' is 0 or a side has no motion of the kind)."""
    rows = []
    for kind, gen, rec in pair_by_kind(generated, recorded):
        row: dict[str, Any] = {"kind": kind, "n_generated": len(gen), "n_recorded": len(rec)}
        for side, records in (("generated", gen), ("recorded", rec)):
            row[f"{side}_still"] = round(float(np.mean([r["still"] for r in records])), 3) if records else None
        for part in ("joints", "root"):
            made, real = (float(np.mean([r[part] for r in rs])) if rs else 0.0 for rs in (gen, rec))
            row[f"{part}_ratio"] = round(made / real, 3) if gen and real > 0 else None
        rows.append(row)
    return rows


def still_roots(tokens_run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "rows": still_table(...)}`` for the rank-1 motions of a token run's sentences
    (generated) and the split's recorded motions."""
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(tokens_run)
    if not module.layout.has_root:
        raise ValueError(f"{tokens_run} writes no root block (data.root_features=false): no root to hold still")
    kind_of = {m: meta["synthetic"]["kind"] for m, meta in zip(dm.corpus.motion_ids, dm.corpus.meta)}
    joints = len(module.layout.joints)
    generated, recorded = [], []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        records = motion_records(result.frames[:, 0, :, :-1], result.lengths[:, 0], joints)
        generated += [(kind_of[m], r) for m, r in zip(batch.motion_ids, records)]
    for batch in dm.eval_dataloader(split, "motions", shard=False):
        records = motion_records(batch.motion[..., :-1], batch.motion_lengths, joints)
        recorded += [(kind_of[m], r) for m, r in zip(batch.motion_ids, records)]
    return {"split": split, "rows": still_table(generated, recorded)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.still_roots TOKENS_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    result = still_roots(*args.positional)
    print(f"{result['split']}: rank-1 motions of its sentences against its recorded motions")
    print("| kind | generated | recorded | still root, generated | recorded | joints' movement, generated / recorded "
          "| root's |\n|---|---:|---:|---:|---:|---:|---:|")  # fmt: skip
    for r in result["rows"]:
        print(f"| {r['kind']} | {r['n_generated']} | {r['n_recorded']} | {r['generated_still']} | "
              f"{r['recorded_still']} | {r['joints_ratio']} | {r['root_ratio']} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
