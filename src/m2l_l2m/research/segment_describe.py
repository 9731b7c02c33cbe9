"""How far would a describer get that describes a motion of several steps a step at a time? Each
test motion of several steps is cut at its true steps (the synthetic meta's spans: an oracle, not
a model), each piece is described by the describer (rank 1), and the clauses are joined in order
("X and then Y", the later clauses without their subject); the joined descriptions are read as
``m2l-eval`` reads descriptions (the steps named in order, seen and held-out orders), beside the
describer's rank-1 descriptions of the whole motions. The ceiling of a describer that finds the
steps itself and describes each (``model.net.step_head``, ``decoding.steps=segments``).
``--misses`` also lists each motion that either misses: its steps, true starts, the head's cuts
(10 Hz frames) and both descriptions, and per kind how many seen-order motions have it and how many
of those the head's descriptions miss.

    python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT] [--misses]
"""

from __future__ import annotations

import json
from typing import Any


def segment_describe(run: str, split: str = "test", misses: bool = False) -> dict[str, Any]:
    """``{"split", "whole": step_accuracy, "by_steps": step_accuracy, "examples": [...]}`` over the
    split's motions of several steps (:func:`~m2l_l2m.data.synthetic.language.step_accuracy`); for
    a describer with a step head also ``cuts_right`` and ``learnt`` (:func:`learnt_cuts`), and with
    ``misses`` the motions either misses (:func:`missed_motions`)."""
    from m2l_l2m.data.step_clauses import step_bounds
    from m2l_l2m.data.synthetic.language import step_accuracy
    from m2l_l2m.decoding.segment_describe import join_clauses
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    wholes, truths, recorded = several_step_motions(dm, split)
    factor, offset = dm.factor, dm.eval_offset
    pieces, owners = [], []
    for k, (motion, truth) in enumerate(zip(wholes, truths)):
        for start, end in step_bounds([s["span"] for s in truth["steps"]], recorded[k]):
            a, b = max(0, (start - offset) // factor), max(1, -(-(end - offset) // factor))
            pieces.append(motion[a : min(b, motion.shape[0])])
            owners.append(k)
    described = module.describe_many(wholes, steps="whole")
    whole = [d[0].text for d in described]
    clauses = [d[0].text for d in module.describe_many(pieces, steps="whole")]
    by_steps = [join_clauses([t for t, o in zip(clauses, owners) if o == k]) for k in range(len(truths))]
    examples = [{"steps": ">".join(s["kind"] for s in t["steps"]), "whole": w, "by_steps": b}
                for t, w, b in zip(truths[:12], whole, by_steps)]  # fmt: skip
    out = {"split": split, "whole": step_accuracy(whole, truths), "by_steps": step_accuracy(by_steps, truths)}
    learnt, cuts = None, None
    if module.model.step_head is not None:
        summary, learnt, cuts = learnt_cuts(module, wholes, described, truths, factor)
        out.update(summary)
    if misses:
        out["misses"] = missed_motions(truths, by_steps, learnt, cuts, factor)
        right = "oracle_right" if learnt is None else "learnt_right"
        out["misses_by_kind"] = misses_by_kind(truths, out["misses"], right)
    return {**out, "examples": examples}


def several_step_motions(dm: Any, split: str) -> tuple[list[Any], list[dict], list[int]]:
    """The split's motions of several steps as the describer reads them (at the evaluation offset,
    down-sampled, z-scored): the motions [T_i, F] (no flag), their synthetic truths and the number
    of frames of each recording (at the recorded rate)."""
    c = dm.corpus
    position = {m: i for i, m in enumerate(c.motion_ids)}
    motions, truths, recorded = [], [], []
    for batch in dm.eval_dataloader(split, "motions", shard=False):
        for i, motion_id in enumerate(batch.motion_ids):
            m = position[motion_id]
            truth = c.meta[m].get("synthetic") or {}
            if len(truth.get("steps") or []) >= 2:
                motions.append(batch.motion[i, : int(batch.motion_lengths[i]), :-1])
                truths.append(truth)
                recorded.append(c.joints[m].shape[0])
    return motions, truths, recorded


def misses_by_kind(truths: list[dict], missed: list[dict], right: str) -> dict[str, dict[str, int]]:
    """Per kind, over the motions of seen orders: ``{"motions": how many have a step of it, "missed":
    how many of those ``missed`` (:func:`missed_motions`' rows) has with ``right`` False}``, the
    kinds by their share missed, highest first."""
    wrong = [m["steps"] for m in missed if not m["held_out"] and not m[right]]
    counts: dict[str, dict[str, int]] = {}
    for truth in truths:
        if truth.get("held_out"):
            continue
        for kind in {s["kind"] for s in truth["steps"]}:
            counts.setdefault(kind, {"motions": 0, "missed": 0})["motions"] += 1
    for steps in wrong:
        for kind in set(steps.split(">")):
            counts[kind]["missed"] += 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1]["missed"] / kv[1]["motions"], kv[0])))


def missed_motions(
    truths: list[dict], oracle: list[str], learnt: list[str] | None, cuts: list[list[int]] | None, factor: int
) -> list[dict[str, Any]]:
    """The motions whose description at the true steps (``oracle``) or by the head's cuts
    (``learnt``, where the describer has a head) does not name their steps in order: each with its
    steps, whether its order is held out, the true starts of its steps after the first and the
    head's ``cuts`` (frames at 10 Hz: the meta's spans over ``factor``) and both descriptions."""
    from m2l_l2m.data.synthetic.language import steps_in_order

    missed = []
    for k, truth in enumerate(truths):
        row = {"steps": ">".join(s["kind"] for s in truth["steps"]), "held_out": bool(truth.get("held_out")),
               "true_starts": [round(s["span"][0] / factor) for s in truth["steps"][1:]],
               "oracle": oracle[k], "oracle_right": steps_in_order(oracle[k], truth["steps"])}  # fmt: skip
        if learnt is not None:
            row.update(cuts=list(cuts[k]), learnt=learnt[k], learnt_right=steps_in_order(learnt[k], truth["steps"]))
        if not (row["oracle_right"] and row.get("learnt_right", True)):
            missed.append(row)
    return missed


def learnt_cuts(
    module: Any, motions: list[Any], whole: list[Any], truths: list[dict], factor: int
) -> tuple[dict[str, Any], list[str], list[list[int]]]:
    """The describer's own step head on the same motions (``whole``: their descriptions as whole
    motions): ``{"cuts_right", "learnt"}``, the share it cuts into as many pieces as the motion has
    steps, each cut within 0.5 s of the true start, and its descriptions a step at a time
    (``decoding.steps=segments``) read as above; then those rank-1 descriptions and the cuts."""
    from m2l_l2m.data.synthetic.language import step_accuracy
    from m2l_l2m.decoding.segment_describe import describe_by_steps, motion_cuts

    cuts = motion_cuts(module.model, motions)
    right = [
        len(c) == len(t["steps"]) - 1 and all(abs(k - s["span"][0] / factor) <= 5 for k, s in zip(c, t["steps"][1:]))
        for c, t in zip(cuts, truths)
    ]
    stepwise = describe_by_steps(module.model, motions, whole, module.vocab, module.decoding_config, cuts=cuts)
    described = [d[0].text for d in stepwise]
    summary = {"cuts_right": round(sum(right) / max(len(right), 1), 4), "learnt": step_accuracy(described, truths)}
    return summary, described, cuts


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.segment_describe M2L_RUN [SPLIT] [--misses]"
    args = parse_arguments(argv, usage, (1, 2), flags=("--misses",))
    if args is None:
        return 2
    print(json.dumps(segment_describe(*args.positional, misses="misses" in args.flags), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
