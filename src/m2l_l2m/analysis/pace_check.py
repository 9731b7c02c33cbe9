"""Does the token model move at the pace its sentence asks for? The period of each rank-1 motion's
cycle against its recording's, per kind and per speed word the sentence names.

    python -m m2l_l2m.analysis.pace_check <l2m_tokens run> [split]

Periods come from :func:`~m2l_l2m.models.steps.motion_period` over the action
(:func:`~m2l_l2m.models.steps.action_span`): the same measure on both sides. A model that ignores
"slowly" writes the same period for slow, unnamed and fast sentences while the recordings' differ;
the mean |velocity| per kind (``m2l-eval``) then misses for the kinds whose test sentences lean
to one speed. Synthetic corpus only (the kinds are the generator's).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

import numpy as np
import torch

from m2l_l2m.analysis.motion_stats import RATE_HZ

NO_WORD = "-"
"""The speed of a sentence that names none."""
ALL_KINDS = "all"


def pace_table(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Records ``{"kind", "speed", "generated", "recorded"}`` (periods in s, 0: no cycle; speed: the
    word's speed or :data:`NO_WORD`) -> one row per (kind, speed), sorted, with ``n``, the shares
    with a cycle (``generated_cyclic``, ``recorded_cyclic``), the median periods over those
    (``generated_s``, ``recorded_s``, None without any) and ``ratio``: the median of generated /
    recorded over the pairs where both have one (None without such a pair)."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        groups[(r["kind"], r["speed"])].append(r)
    rows = []
    for (kind, speed), group in sorted(groups.items()):
        gen = np.array([r["generated"] for r in group], dtype=float)
        rec = np.array([r["recorded"] for r in group], dtype=float)
        both = (gen > 0) & (rec > 0)
        median = lambda x: round(float(np.median(x)), 3) if len(x) else None  # noqa: E731
        rows.append({"kind": kind, "speed": speed, "n": len(group),
                     "generated_cyclic": round(float((gen > 0).mean()), 3),
                     "recorded_cyclic": round(float((rec > 0).mean()), 3),
                     "generated_s": median(gen[gen > 0]), "recorded_s": median(rec[rec > 0]),
                     "ratio": median(gen[both] / rec[both])})  # fmt: skip
    return rows


def periods(frames: torch.Tensor, lengths: torch.Tensor) -> list[float]:
    """Each motion's period in seconds (0: none) over its action: frames [B, T, F] (no flag)."""
    from m2l_l2m.models.steps import action_span, motion_period

    lengths = lengths.to(frames.device)
    return [float(p) / RATE_HZ for p in motion_period(frames, lengths, action_span(frames, lengths))]


def pace_check(tokens_run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "rows": pace_table(...), "all_kinds": the same over all kinds, per speed word}``
    for the rank-1 motions of a token run's sentences."""
    from m2l_l2m.analysis.token_oracles import _variants, load_synthetic_run
    from m2l_l2m.data.synthetic import attributes

    module, dm, _ = load_synthetic_run(tokens_run)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    records = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        with torch.no_grad():
            variants = _variants(module, batch)
        (gen, gen_lengths), (rec, rec_lengths) = variants["generated"], variants["recorded"]
        generated = periods(gen[..., :-1], gen_lengths)
        recorded = periods(rec[..., :-1], rec_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            records.append({"kind": dm.corpus.meta[position[motion_id]]["synthetic"]["kind"],
                            "speed": attributes(batch.texts[i])["speed"] or NO_WORD,
                            "generated": generated[i], "recorded": recorded[i]})  # fmt: skip
    return {"split": split, "rows": pace_table(records),
            "all_kinds": pace_table({**r, "kind": ALL_KINDS} for r in records)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (1, 2):
        print("usage: python -m m2l_l2m.analysis.pace_check TOKENS_RUN [SPLIT]", file=sys.stderr)
        return 2
    result = pace_check(*args)
    print(json.dumps(result, indent=1))
    print(f"{'kind':>10} {'speed':>6} {'n':>4}  period generated / recorded (s)  ratio  cyclic gen / rec")
    for r in result["rows"] + result["all_kinds"]:
        print(f"{r['kind']:>10} {r['speed']:>6} {r['n']:4d}  {r['generated_s']!s:>8} / {r['recorded_s']!s:<8}"
              f"  {r['ratio']!s:>6}  {r['generated_cyclic']:.2f} / {r['recorded_cyclic']:.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
