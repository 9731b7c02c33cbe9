"""Does a language-to-motion run write the steps its sentence names, in order? The rank-1 motion of
each test sentence of a motion of several steps, read by the step reader fit on the corpus's
recorded training motions, against the steps the sentence names (read from it as the evaluation
reads descriptions), for orders seen in training and held out of it; the recordings of the same
sentences read the same way, as the ceiling; the jerk at the generated motions' step boundaries
against the recordings'.

    python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT]
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np


def step_generation(run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", group: {"n", "generated", "recorded"}, "transitions": {...}}`` for the groups
    ``seen`` and ``held_out``: the share of sentences whose rank-1 motion (and whose recording)
    reads as the sentence's steps in order."""
    from m2l_l2m.data.synthetic.language import read_steps
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.metrics.step_reader import runs
    from m2l_l2m.metrics.transitions import boundaries, transition_jerk
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    reader = train_step_reader(dm)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    groups: dict[str, dict[str, list[bool]]] = {g: {"generated": [], "recorded": []} for g in ("seen", "held_out")}
    jerks: dict[str, list[dict]] = {"generated": [], "recorded": []}
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            truth = dm.corpus.meta[position[motion_id]].get("synthetic") or {}
            named = [s["kind"] for s in read_steps(batch.texts[i])]
            if not truth.get("steps") or len(named) < 2:
                continue
            group = groups["held_out" if truth.get("held_out") else "seen"]
            n = int(result.lengths[i, 0])
            generated = result.frames[i, 0, :n, :-1].cpu().numpy()
            recorded = batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy()
            for name, motion in (("generated", generated), ("recorded", recorded)):
                kinds = reader.frame_kinds(motion)
                found = runs(kinds, reader.min_run)
                group[name].append([k for k, _ in found] == named)
                jerks[name].append(transition_jerk(motion, boundaries([length for _, length in found])))
    out: dict[str, Any] = {"split": split}
    for name, group in groups.items():
        out[name] = {"n": len(group["generated"]), **{k: _share(v) for k, v in group.items()}}
    out["transitions"] = {name: {key: _mean([r[key] for r in rows]) for key in ("peak", "area")}
                          for name, rows in jerks.items()}  # fmt: skip
    return out


def _share(hits: list[bool]) -> float | None:
    return round(float(np.mean(hits)), 4) if hits else None


def _mean(values: list[float | None]) -> float | None:
    real = [v for v in values if v is not None]
    return round(float(np.mean(real)), 3) if real else None


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    print(json.dumps(step_generation(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
