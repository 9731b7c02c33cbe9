"""How far would a describer get that describes a motion of several steps a step at a time? Each
test motion of several steps is cut at its true steps (the synthetic meta's spans: an oracle, not
a model), each piece is described by the describer (rank 1), and the clauses are joined in order
("X and then Y", the later clauses without their subject); the joined descriptions are read as
``m2l-eval`` reads descriptions (the steps named in order, seen and held-out orders), beside the
describer's own rank-1 descriptions of the whole motions. The ceiling of a describer that finds
the steps itself and describes each (a segmenter is not built).

    python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT]
"""

from __future__ import annotations

import json
from typing import Any


def joined(clauses: list[str]) -> str:
    """Clauses in order as one description: "a man walks" + "a man waves" -> "a man walks and then waves"."""
    from m2l_l2m.data.clauses import subject_length

    words = clauses[0].split()
    for clause in clauses[1:]:
        tokens = clause.split()
        words += ["and", "then", *tokens[subject_length(tokens) :]]
    return " ".join(words)


def segment_describe(run: str, split: str = "test") -> dict[str, Any]:
    """``{"split", "whole": step_accuracy, "by_steps": step_accuracy, "examples": [...]}`` over the
    split's motions of several steps (:func:`~m2l_l2m.data.synthetic.language.step_accuracy`)."""
    from m2l_l2m.data.step_clauses import step_bounds
    from m2l_l2m.data.synthetic.language import step_accuracy
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    c, factor, offset = dm.corpus, dm.factor, dm.eval_offset
    wholes, pieces, owners, truths = [], [], [], []
    for batch in dm.eval_dataloader(split, "motions", shard=False):
        for i, motion_id in enumerate(batch.motion_ids):
            m = c.motion_ids.index(motion_id)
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
    whole = [d[0].text for d in module.describe_many(wholes)]
    clauses = [d[0].text for d in module.describe_many(pieces)]
    by_steps = [joined([t for t, o in zip(clauses, owners) if o == k]) for k in range(len(truths))]
    examples = [{"steps": ">".join(s["kind"] for s in t["steps"]), "whole": w, "by_steps": b}
                for t, w, b in zip(truths[:12], whole, by_steps)]  # fmt: skip
    return {"split": split, "whole": step_accuracy(whole, truths), "by_steps": step_accuracy(by_steps, truths),
            "examples": examples}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    print(json.dumps(segment_describe(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
