"""Does a generator give each step of a sentence of several steps the side, direction and count the
sentence names for it? The rank-1 motion of each such test sentence is read by the step reader
(fit on the recorded training motions); where it reads the named steps in order, it is cut at the
reader's step boundaries and each piece is judged as a motion of its own: its side and direction by
the round trip (the describer's rank-1 description of the piece, read as ``m2l-eval`` reads
descriptions) and, apart (``judged``), by the attribute judge (a random forest per kind fit on the
recorded training motions and steps, :mod:`m2l_l2m.metrics.attribute_judge`: no model reads the
piece), its count by the cycle counter (fit on the recorded training motions, as ``m2l-eval``'s
count figure). A step of a motion not read in order counts as missed. The recordings of the same
sentences, read and cut the same way, are the ceiling. ``--alone``: also each sentence's clauses
written alone, each as a sentence of its own, judged the same way (``alone``): where the joined
motion loses what its clauses alone have, the joining or the cut loses it.

    python -m m2l_l2m.research.step_attributes L2M_RUN M2L_RUN [SPLIT] [--alone]
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ATTRIBUTES = ("side", "direction", "count")


@dataclass
class StepScores:
    """Per attribute the hits of every step whose sentence names it (``all``: a step of a motion not
    read in order is a miss) and of the steps of motions read in order (``read``), and the latter
    per kind of step (``read_by_kind``)."""

    all: dict[str, list[bool]] = field(default_factory=lambda: {a: [] for a in ATTRIBUTES})
    read: dict[str, list[bool]] = field(default_factory=lambda: {a: [] for a in ATTRIBUTES})
    read_by_kind: dict[str, dict[str, list[bool]]] = field(default_factory=lambda: {a: {} for a in ATTRIBUTES})

    def summary(self) -> dict[str, Any]:
        """Per attribute ``{"n", "share", "n_read", "share_read", "by_kind": {kind: [hits, n]}}``."""
        share = lambda hits: round(float(np.mean(hits)), 4) if hits else None  # noqa: E731
        return {a: {"n": len(self.all[a]), "share": share(self.all[a]), "n_read": len(self.read[a]),
                    "share_read": share(self.read[a]),
                    "by_kind": {k: [sum(h), len(h)] for k, h in sorted(self.read_by_kind[a].items())}}
                for a in ATTRIBUTES}  # fmt: skip


def step_pieces(reader: Any, motion: np.ndarray, named: list[str]) -> list[np.ndarray] | None:
    """The motion [T, F] cut at the step reader's boundaries, a piece per step, where the reader
    reads ``named`` in order; else None."""
    from m2l_l2m.metrics.step_reader import runs

    found = runs(reader.frame_kinds(motion), reader.min_run)
    if [kind for kind, _ in found] != named:
        return None
    ends = np.cumsum([n for _, n in found])
    return [motion[a:b] for a, b in zip([0, *ends[:-1]], ends)]


def score_steps(scores: StepScores, named: list[dict], pieces: list[np.ndarray] | None, descriptions: list[str],
                counter: Any, judge: Any = None) -> None:  # fmt: skip
    """Adds one sentence's steps (``named``: their attributes as the sentence names them) to
    ``scores``: ``pieces`` (None: not read in order) with their rank-1 ``descriptions``; with a
    ``judge`` (:class:`~m2l_l2m.metrics.attribute_judge.AttributeJudge`) the sides and directions
    are its reading of the pieces instead of the descriptions'."""
    from m2l_l2m.data.synthetic.language import attributes

    for k, step in enumerate(named):
        for attribute in ATTRIBUTES:
            if step[attribute] is None:
                continue
            if pieces is None:
                scores.all[attribute].append(False)
                continue
            if attribute == "count":
                hit = counter.count(pieces[k], str(step["kind"])) == step["count"]
            elif judge is not None:
                hit = judge.predict(pieces[k], str(step["kind"]), attribute) == step[attribute]
            else:
                hit = attributes(descriptions[k])[attribute] == step[attribute]
            scores.all[attribute].append(hit)
            scores.read[attribute].append(hit)
            scores.read_by_kind[attribute].setdefault(str(step["kind"]), []).append(hit)


def clauses_alone(module: Any, texts: list[str], named: list[list[dict]], counter: Any, judge: Any) -> dict[str, Any]:
    """:class:`StepScores`' summary of each text's clauses written alone
    (:func:`~m2l_l2m.research.step_generation.clause_pieces`), a piece per clause, sides and
    directions by ``judge``, counts by ``counter``; a text whose clauses are not as many as its
    ``named`` steps is missed."""
    from m2l_l2m.research.step_generation import clause_pieces

    scores = StepScores()
    for steps, pieces in zip(named, clause_pieces(module, texts), strict=True):
        score_steps(scores, steps, pieces if len(pieces) == len(steps) else None, [], counter, judge)
    return scores.summary()


def step_attributes(generator_run: str, describer_run: str, split: str = "test", alone: bool = False) -> dict[str, Any]:
    """``{"split", "n", "generated"|"recorded": {attribute: {"n", "share", "n_read", "share_read"}},
    "judged": {"generated"|"recorded": the same}}`` over the split's sentences of several steps
    (:class:`StepScores`; ``judged``: sides and directions by the attribute judge); with ``alone``
    also ``"alone"``: :func:`clauses_alone`."""
    import torch

    from m2l_l2m.data.synthetic.language import read_steps
    from m2l_l2m.evaluation.kind_judging import train_attribute_judge, train_step_reader
    from m2l_l2m.research.runs import load_describer, load_synthetic_run

    module, dm, counter = load_synthetic_run(generator_run)
    describer, _ = load_describer(describer_run)
    reader, judge = train_step_reader(dm), train_attribute_judge(dm)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    sentences, texts = [], []  # (the steps named, {"generated"|"recorded": pieces or None}), the sentences
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            if not (dm.corpus.meta[position[motion_id]].get("synthetic") or {}).get("steps"):
                continue
            named = read_steps(batch.texts[i])
            if len(named) < 2:
                continue
            motions = {
                "recorded": batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy(),
                "generated": result.frames[i, 0, : max(int(result.lengths[i, 0]), 1), :-1].cpu().numpy(),
            }
            kinds = [str(s["kind"]) for s in named]
            sentences.append((named, {k: step_pieces(reader, m, kinds) for k, m in motions.items()}))
            texts.append(batch.texts[i])
    out: dict[str, Any] = {"split": split, "n": len(sentences), "judged": {}}
    for name in ("generated", "recorded"):
        pieces = [p for _, cut in sentences for p in (cut[name] or [])]
        described = describer.describe_many([torch.from_numpy(p).float() for p in pieces], steps="whole")
        rank1, scores, judged = iter([d[0].text for d in described]), StepScores(), StepScores()
        for named, cut in sentences:
            pieces_of = cut[name]
            descriptions = [next(rank1) for _ in pieces_of or []]
            score_steps(scores, named, pieces_of, descriptions, counter)
            score_steps(judged, named, pieces_of, descriptions, counter, judge)
        out[name], out["judged"][name] = scores.summary(), judged.summary()
    if alone:
        out["alone"] = clauses_alone(module, texts, [named for named, _ in sentences], counter, judge)
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.step_attributes L2M_RUN M2L_RUN [SPLIT] [--alone]"
    args = parse_arguments(argv, usage, (2, 3), flags=("--alone",))
    if args is None:
        return 2
    print(json.dumps(step_attributes(*args.positional, alone="alone" in args.flags), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
