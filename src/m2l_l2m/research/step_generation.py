"""Does a language-to-motion run write the steps its sentence names, in order? ``m2l-eval``'s
figures of the sentences of several steps (:mod:`m2l_l2m.evaluation.step_generation`) without the
round trip's describer: the rank-1 motion of each sentence of a motion of several steps of a split,
read by the step reader fit on the corpus's recorded training motions, against the steps the
sentence names; the recordings as the ceiling; the jerk at the step boundaries.

    python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT]
"""

from __future__ import annotations

import json
from typing import Any


def step_generation(run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "seen"|"held_out": {"n", "generated", "recorded"}, "transitions": {...}}``
    (:func:`~m2l_l2m.evaluation.step_generation.step_generation_figures`)."""
    from m2l_l2m.data.synthetic.language import read_steps
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.evaluation.step_generation import StepSentence, step_generation_figures
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    reader = train_step_reader(dm)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    sentences: list[StepSentence] = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            truth = dm.corpus.meta[position[motion_id]].get("synthetic") or {}
            named = [s["kind"] for s in read_steps(batch.texts[i])]
            if not truth.get("steps") or len(named) < 2:
                continue
            n = int(result.lengths[i, 0])
            sentences.append(StepSentence(
                named, bool(truth.get("held_out")), batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy(),
                result.frames[i, 0, : max(n, 1), :-1].cpu().numpy()))  # fmt: skip
    return {"split": split, **step_generation_figures(reader, sentences)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    print(json.dumps(step_generation(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
