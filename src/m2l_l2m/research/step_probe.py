"""Does the describer's encoder know which step each frame belongs to, where its step head does not
see a start? A linear probe (a logistic regression) is fit on the encoder's outputs of the training
split's motions to each frame's true kind (the synthetic meta's spans), and reads the test split's
motions of several steps: its frame accuracy, and the share of motions whose runs of one probed
kind cut them where the steps start (as many pieces as steps, each cut within 0.5 s), beside the
step head's own cuts. A probe that cuts far more motions right than the head says that the encoder
holds the steps and the head's training signal (a start label on 3 frames of each boundary) is
what misses them.

    python -m m2l_l2m.research.step_probe M2L_RUN [SPLIT] [penalty=P] [shortest=N] [start_weight=W]

``penalty`` and ``shortest``: the segmentation's settings for a kind head
(:func:`~m2l_l2m.models.step_kinds.segment_cuts`; the head's own without them); ``start_weight``
that of the start logit for the two heads together (:mod:`~m2l_l2m.models.step_kinds_starts`).
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

SETTINGS = ("penalty", "shortest", "start_weight")
"""The segmentation's settings a kind head may be given (the start weight: both heads together)."""
CUT_TOLERANCE = 5
"""Frames (10 Hz) a cut may lie from the true start and count as right: 0.5 s, as segment_describe."""


def encoder_frames(module: Any, dm: Any, split: str) -> tuple[list[np.ndarray], list[np.ndarray], list[dict]]:
    """The split's motions at the evaluation offset: per motion the encoder's outputs [T, C], the
    motion's frames [T, F] (no flag) and its synthetic truth."""
    import torch

    c = dm.corpus
    position = {m: i for i, m in enumerate(c.motion_ids)}
    values, frames, truths = [], [], []
    with torch.no_grad():
        for batch in dm.eval_dataloader(split, "motions", shard=False):
            _, outputs, _ = module.model.encoder.encode(batch.motion, batch.motion_lengths)
            for i, motion_id in enumerate(batch.motion_ids):
                n = int(batch.motion_lengths[i])
                values.append(outputs[i, :n].numpy())
                frames.append(batch.motion[i, :n, :-1])
                truths.append(c.meta[position[motion_id]]["synthetic"])
    return values, frames, truths


def probe_cuts(kinds: list[str], min_run: int = 8) -> list[int]:
    """The frames where the probe's runs of one kind (runs under ``min_run`` merged into a
    neighbour, as the step reader does) change: the cuts it would make."""
    from m2l_l2m.metrics.step_reader import runs

    cuts, t = [], 0
    for _, length in runs(kinds, min_run)[:-1]:
        t += length
        cuts.append(t)
    return cuts


def how_cut(cuts: list[int], truth: dict, factor: int) -> str:
    """``right``, ``more`` or ``fewer`` cuts than the motion has steps after the first, or ``off``:
    as many, one of them more than :data:`CUT_TOLERANCE` from its start."""
    starts = len(truth["steps"]) - 1
    if len(cuts) != starts:
        return "more" if len(cuts) > starts else "fewer"
    return "right" if cuts_right(cuts, truth, factor) else "off"


def cuts_right(cuts: list[int], truth: dict, factor: int) -> bool:
    """Whether ``cuts`` cut the motion into its steps, each within :data:`CUT_TOLERANCE` of the start."""
    starts = [s["span"][0] / factor for s in truth["steps"][1:]]
    return len(cuts) == len(starts) and all(abs(c - s) <= CUT_TOLERANCE for c, s in zip(cuts, starts))


def head_cuts_with(module: Any, motions: list[Any], settings: dict[str, Any]) -> list[list[int]]:
    """The describer's step head's cuts of ``motions`` [T, F] (no flag); a kind head's with the
    segmentation's ``settings`` (:data:`SETTINGS`) where given, its own otherwise.

    :raises ValueError: for a setting the head does not have.
    """
    from m2l_l2m.decoding.segment_describe import motion_cuts

    set_segmentation(module.model.step_head, settings)
    return motion_cuts(module.model, motions)


def set_segmentation(head: Any, settings: dict[str, Any]) -> None:
    """Give a step ``head`` the segmentation's ``settings`` (:data:`SETTINGS`), each cast to the
    type of the head's own value.

    :raises ValueError: for a setting the head does not have.
    """
    for name, value in settings.items():
        if not hasattr(head, name):
            raise ValueError(f"the describer's {head.target} head has no setting {name!r}")
        setattr(head, name, type(getattr(head, name))(value))


def head_frame_kinds(module: Any, values: list[np.ndarray], motions: list[Any]) -> list[list[str]]:
    """A kind head's most probable kind of each frame, from each motion's encoder outputs ``values``
    [T, C] (:func:`encoder_frames`) and its frames ``motions`` [T, F] (no flag)."""
    import torch

    from m2l_l2m.data.datasets import KINDS

    head = module.model.step_head
    out = []
    with torch.no_grad():
        for encoded, motion in zip(values, motions):
            flagged = torch.cat([motion, motion.new_ones(motion.shape[0], 1)], dim=1)[None]
            logits = head(torch.from_numpy(encoded)[None], flagged, torch.tensor([motion.shape[0]]))
            out.append([KINDS[k] for k in logits[0, :, : len(KINDS)].argmax(-1).tolist()])
    return out


def frame_errors(read: list[list[str]], truths: list[list[str]], starts: list[list[float]]) -> dict[str, Any]:
    """Where a head's frame kinds ``read`` miss the ``truths`` (per motion, frame by frame): the
    share of frames missed within :data:`CUT_TOLERANCE` of a true step start and elsewhere, and the
    five commonest (true > read) confusions elsewhere.

    >>> frame_errors([["a", "b", "b", "a"]], [["a", "a", "b", "b"]], [[2.0]])["near_starts"]
    0.5
    >>> frame_errors([["a"] * 9 + ["b"]], [["a"] * 10], [[1.0]])["confusions"]
    {'a > b': 1}
    """
    from collections import Counter

    counts = {"near": [0, 0], "elsewhere": [0, 0]}
    confusions: Counter[str] = Counter()
    for row, truth, cuts in zip(read, truths, starts):
        for t, (r, k) in enumerate(zip(row, truth)):
            where = "near" if any(abs(t - c) <= CUT_TOLERANCE for c in cuts) else "elsewhere"
            counts[where][0] += r != k
            counts[where][1] += 1
            if r != k and where == "elsewhere":
                confusions[f"{k} > {r}"] += 1
    share = {w: (round(m / n, 4) if n else None) for w, (m, n) in counts.items()}
    top = dict(confusions.most_common(5))
    return {"near_starts": share["near"], "elsewhere": share["elsewhere"], "confusions": top}


def step_probe(run: str, split: str = "test", settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"frame_accuracy", "probe_cuts_right", "head_frame_accuracy", "head_frame_errors",
    "head_cuts_right", "head_misses", "n", "pairs"}`` over the split's motions of several steps;
    ``head_frame_accuracy`` and ``head_frame_errors`` (:func:`frame_errors`): a kind head's own (None
    for a start head); ``head_misses``: the head's other cuts by :func:`how_cut`;
    ``pairs``: per step order the probe's and the head's rights."""
    from sklearn.linear_model import LogisticRegression

    from m2l_l2m.evaluation.kind_judging import frame_kinds
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    factor, offset = dm.factor, dm.eval_offset
    train_values, _, train_truths = encoder_frames(module, dm, "train")
    labels = [frame_kinds(t, len(v), factor, offset) for v, t in zip(train_values, train_truths)]
    probe = LogisticRegression(max_iter=2000, C=1.0).fit(np.concatenate(train_values), sum(labels, []))
    values, frames, truths = encoder_frames(module, dm, split)
    several = [i for i, t in enumerate(truths) if len(t.get("steps") or []) >= 2]
    predicted = {i: [str(k) for k in probe.predict(values[i])] for i in several}
    truth_labels = {i: frame_kinds(truths[i], len(values[i]), factor, offset) for i in several}
    hits = sum(sum(p == t for p, t in zip(predicted[i], truth_labels[i])) for i in several)
    probe_right = {i: cuts_right(probe_cuts(predicted[i]), truths[i], factor) for i in several}
    head_right, misses = dict.fromkeys(several, False), {"more": 0, "fewer": 0, "off": 0}
    head_accuracy, errors = None, None
    if module.model.step_head is not None and module.model.step_head.target != "starts":
        read = head_frame_kinds(module, [values[i] for i in several], [frames[i] for i in several])
        head_hits = sum(sum(p == t for p, t in zip(r, truth_labels[i])) for r, i in zip(read, several))
        head_accuracy = round(head_hits / max(sum(len(truth_labels[i]) for i in several), 1), 4)
        starts = [[s["span"][0] / factor for s in truths[i]["steps"][1:]] for i in several]
        errors = frame_errors(read, [truth_labels[i] for i in several], starts)
    if module.model.step_head is not None:
        cuts = head_cuts_with(module, [frames[i] for i in several], settings or {})
        head_right = {i: cuts_right(c, truths[i], factor) for i, c in zip(several, cuts)}
        for i, c in zip(several, cuts):
            if (how := how_cut(c, truths[i], factor)) != "right":
                misses[how] += 1
    pairs: dict[str, list[int]] = {}
    for i in several:
        order = ">".join(s["kind"] for s in truths[i]["steps"])
        pairs.setdefault(order, [0, 0, 0])
        pairs[order] = [pairs[order][0] + 1, pairs[order][1] + probe_right[i], pairs[order][2] + head_right[i]]
    share = lambda d: round(sum(d.values()) / max(len(d), 1), 4)  # noqa: E731
    return {
        "split": split,
        "n": len(several),
        "frame_accuracy": round(hits / max(sum(len(truth_labels[i]) for i in several), 1), 4),
        "probe_cuts_right": share(probe_right),
        "head_frame_accuracy": head_accuracy,
        "head_frame_errors": errors,
        "head_cuts_right": share(head_right),
        "head_misses": misses,
        "pairs (n probe head)": {order: " ".join(map(str, v)) for order, v in sorted(pairs.items())},
    }


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.step_probe M2L_RUN [SPLIT] [penalty=P] [shortest=N] [start_weight=W]"
    args = parse_arguments(argv, usage, (1, 2), settings=True)
    if args is None:
        return 2
    unknown = set(args.settings) - set(SETTINGS)
    if unknown:
        print(f"usage: {usage}\nunknown settings: {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    print(json.dumps(step_probe(*args.positional, settings=args.settings), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
