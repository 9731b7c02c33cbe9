"""How well the cycle counter reads recordings, whose true counts the generator knows: the ceiling of
every count figure (``count_fidelity``, ``token_oracles``, ``count_samples``).

    python -m m2l_l2m.research.counter_check <l2m or l2m_tokens run> [split ...]

The counter is fit on the run's recorded training motions, as ``m2l-eval`` fits it; then it reads
each split's recorded motions that have a count. Synthetic corpus only.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any


def counter_check(run: str, splits: tuple[str, ...] = ("train", "val", "test")) -> dict[str, Any]:
    """``{"rules": {kind: the counter's rule}, split: {"n", "right" (share), "kinds": {kind: [n,
    share]}}}`` for each split."""
    from m2l_l2m.evaluation.kind_judging import recorded_motions
    from m2l_l2m.evaluation.l2m import synthetic_counts
    from m2l_l2m.research.runs import load_synthetic_run

    _, dm, counter = load_synthetic_run(run)
    out: dict[str, Any] = {"rules": {k: dataclasses.asdict(r) for k, r in counter.rules.items()}}
    for split in splits:
        motions, kinds = recorded_motions(dm, split)
        hits: dict[str, list[bool]] = {}
        for motion, kind, count in zip(motions, kinds, synthetic_counts(dm.corpus, split)):
            if count is not None and kind in counter.rules:
                hits.setdefault(kind, []).append(counter.count(motion, kind) == count)
        every = [h for row in hits.values() for h in row]
        out[split] = {
            "n": len(every),
            "right": sum(every) / len(every) if every else None,
            "kinds": {k: [len(v), round(sum(v) / len(v), 3)] for k, v in sorted(hits.items())},
        }
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.counter_check RUN [SPLIT ...]", (1, 4))
    if args is None:
        return 2
    run, *splits = args.positional
    result = counter_check(run, tuple(splits) or ("train", "val", "test"))
    print(json.dumps(result, indent=1))
    for split, r in result.items():
        if split != "rules":
            print(f"{split:>5}: {r['right']:.1%} of {r['n']} recordings read right" if r["n"] else f"{split}: none")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
