"""How far would a describer get that describes a motion of several steps a step at a time? Each
test motion of several steps is cut at its true steps (the synthetic meta's spans: an oracle, not
a model), each piece is described by the describer (rank 1), and the clauses are joined in order
("X and then Y", the later clauses without their subject); the joined descriptions are read as
``m2l-eval`` reads descriptions (the steps named in order, seen and held-out orders), beside the
describer's rank-1 descriptions of the whole motions. The ceiling of a describer that finds the
steps itself and describes each (``model.net.step_head``, ``decoding.steps=segments``).

    python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT]
"""

from __future__ import annotations

import json
from typing import Any


def segment_describe(run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "whole": step_accuracy, "by_steps": step_accuracy, "examples": [...]}`` over the
    split's motions of several steps (:func:`~m2l_l2m.data.synthetic.language.step_accuracy`); for
    a describer with a step head also ``cuts_right`` and ``learnt`` (:func:`learnt_cuts`)."""
    from m2l_l2m.data.step_clauses import step_bounds
    from m2l_l2m.data.synthetic.language import step_accuracy
    from m2l_l2m.decoding.segment_describe import join_clauses
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    c, factor, offset = dm.corpus, dm.factor, dm.eval_offset
    position = {m: i for i, m in enumerate(c.motion_ids)}
    wholes, pieces, owners, truths = [], [], [], []
    for batch in dm.eval_dataloader(split, "motions", shard=False):
        for i, motion_id in enumerate(batch.motion_ids):
            m = position[motion_id]
            truth = c.meta[m].get("synthetic") or {}
            if len(truth.get("steps") or []) < 2:
                continue
            motion = batch.motion[i, : int(batch.motion_lengths[i]), :-1]
            wholes.append(motion)
            truths.append(truth)
            for start, end in step_bounds([s["span"] for s in truth["steps"]], c.joints[m].shape[0]):
                a, b = max(0, (start - offset) // factor), max(1, -(-(end - offset) // factor))
                pieces.append(motion[a : min(b, motion.shape[0])])
                owners.append(len(truths) - 1)
    described = module.describe_many(wholes, steps="whole")
    whole = [d[0].text for d in described]
    clauses = [d[0].text for d in module.describe_many(pieces, steps="whole")]
    by_steps = [join_clauses([t for t, o in zip(clauses, owners) if o == k]) for k in range(len(truths))]
    examples = [{"steps": ">".join(s["kind"] for s in t["steps"]), "whole": w, "by_steps": b}
                for t, w, b in zip(truths[:12], whole, by_steps)]  # fmt: skip
    out = {"split": split, "whole": step_accuracy(whole, truths), "by_steps": step_accuracy(by_steps, truths)}
    if module.model.step_head is not None:
        out.update(learnt_cuts(module, wholes, described, truths, factor))
    return {**out, "examples": examples}


def learnt_cuts(module: Any, motions: list[Any], whole: list[Any], truths: list[dict], factor: int) -> dict[str, Any]:
    """The describer's own step head on the same motions (``whole``: their descriptions as whole
    motions): the share it cuts into as many pieces as the motion has steps, each cut within 0.5 s
    of the true start, and its descriptions a step at a time (``decoding.steps=segments``) read as above."""
    from m2l_l2m.data.synthetic.language import step_accuracy
    from m2l_l2m.decoding.segment_describe import describe_by_steps, motion_cuts

    cuts = motion_cuts(module.model, motions)
    right = [
        len(c) == len(t["steps"]) - 1 and all(abs(k - s["span"][0] / factor) <= 5 for k, s in zip(c, t["steps"][1:]))
        for c, t in zip(cuts, truths)
    ]
    stepwise = describe_by_steps(module.model, motions, whole, module.vocab, module.decoding_config, cuts=cuts)
    described = [d[0].text for d in stepwise]
    return {"cuts_right": round(sum(right) / max(len(right), 1), 4), "learnt": step_accuracy(described, truths)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    print(json.dumps(segment_describe(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
