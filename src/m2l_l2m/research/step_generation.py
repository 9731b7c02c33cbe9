"""Does a language-to-motion run write the steps its sentence names, in order? ``m2l-eval``'s
figures of the sentences of several steps (:mod:`m2l_l2m.evaluation.step_generation`) without the
round trip's describer: the rank-1 motion of each sentence of a motion of several steps of a split,
read by the step reader fit on the corpus's recorded training motions, against the steps the
sentence names; the recordings as the ceiling; the jerk at the step boundaries.

    python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT]
"""

from __future__ import annotations

import json
from dataclasses import replace
from typing import Any


def step_generation(run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "seen"|"held_out": {"n", "generated", "recorded"}, "transitions": {...}}``
    (:func:`~m2l_l2m.evaluation.step_generation.step_generation_figures`)."""
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.evaluation.step_generation import step_generation_figures, step_sentence
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    reader = train_step_reader(dm)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    sentences = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            recorded = batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy()
            sentence = step_sentence(dm.corpus.meta[position[motion_id]].get("synthetic"), batch.texts[i], recorded)
            if sentence is not None:
                n = max(int(result.lengths[i, 0]), 1)
                sentences.append(replace(sentence, generated=result.frames[i, 0, :n, :-1].cpu().numpy()))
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
