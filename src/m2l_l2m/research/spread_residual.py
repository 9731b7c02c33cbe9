"""How far the token model's posture head misses a motion's amplitude. With a tokenizer that carries
each motion's spread (``model.net.spread``), the head writes the log spread from the sentence; all
W motions of a sentence then share it. This sets the head's log spread against the one the
tokenizer reads off the recorded motion of each annotation, and splits the miss into a factor
shared by the motion's features (its amplitude: the mean over features) and the rest. Beside it,
how much the recordings of one kind differ in that amplitude. The first is the scale a draw of
each motion's amplitude (``generation.spread_draw``) would need to be as uncertain as the head is;
the second the scale at which W motions differ as recordings of a kind do.

    python -m m2l_l2m.research.spread_residual TOKENS_RUN [SPLIT ...]

Splits default to ``train test``. Log units (natural log of the z-score spread).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from typing import Any

import numpy as np
import torch

from m2l_l2m.errors import UsageError


def spread_residuals(run: str, splits: tuple[str, ...] = ("train", "test")) -> dict[str, Any]:
    """Per split ``{"annotations", "amplitude_miss": {"mean", "std"} (the head's log spread minus
    the recording's, averaged over features, over annotations), "feature_miss_std" (what is left
    per feature once the amplitude's miss is taken out), "recorded_amplitude_std" (the std of the
    recordings' amplitude within a kind, one value per motion, mean over kinds), "per_kind": {kind:
    that std}}``."""
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    tokenizer = module.tokenizer
    if not tokenizer.cfg.spread:
        raise UsageError(f"{run}: its tokenizer carries no spread (model.net.spread), so the head writes none")
    features = tokenizer.cfg.motion_features
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    out: dict[str, Any] = {}
    for split in splits:
        misses, rests = [], []
        amplitude: dict[str, float] = {}
        kind_of: dict[str, str] = {}
        for batch in dm.eval_dataloader(split, "annotations", shard=False):
            with torch.no_grad():
                recorded = tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)
                context = module.model.initial_state(batch.words, batch.word_lengths)[1]
                predicted = module.model.predict(context)[0][:, features:]
            truth = recorded.spread.log()
            miss = predicted - truth  # [B, F]
            shared = miss.mean(-1)
            misses += shared.tolist()
            rests += (miss - shared[:, None]).flatten().tolist()
            for motion_id, value in zip(batch.motion_ids, truth.mean(-1).tolist()):
                if motion_id in amplitude:  # a motion of several annotations counts once
                    continue
                truths = dm.corpus.meta[position[motion_id]].get("synthetic")
                if truths is None:
                    raise UsageError("spread_residual needs the synthetic corpus: its motions carry their kinds")
                amplitude[motion_id], kind_of[motion_id] = value, str(truths["kind"])
        by_kind: dict[str, list[float]] = defaultdict(list)
        for motion_id, value in amplitude.items():
            by_kind[kind_of[motion_id]].append(value)
        per_kind = {k: round(float(np.std(v)), 4) for k, v in sorted(by_kind.items()) if len(v) > 1}
        out[split] = {
            "annotations": len(misses),
            "amplitude_miss": {"mean": round(float(np.mean(misses)), 4), "std": round(float(np.std(misses)), 4)},
            "feature_miss_std": round(float(np.std(rests)), 4),
            "recorded_amplitude_std": round(float(np.mean(list(per_kind.values()))), 4) if per_kind else None,
            "per_kind": per_kind,
        }
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.spread_residual TOKENS_RUN [SPLIT ...]", (1, 4))
    if args is None:
        return 2
    run, *splits = args.positional
    result = spread_residuals(run, tuple(splits) or ("train", "test"))
    print(json.dumps(result, indent=1))
    for split, r in result.items():
        print(f"{split}: the head's amplitude misses by {r['amplitude_miss']['mean']:+.3f} +- "
              f"{r['amplitude_miss']['std']:.3f} (log), per feature beyond it +- {r['feature_miss_std']:.3f}; "
              f"recordings of a kind differ by +- {r['recorded_amplitude_std']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
