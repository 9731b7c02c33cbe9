"""Why does a describer name one step of a motion of several? Teacher-forced on the references of
the test motions of several steps, where the first step's clause ends: how likely the model finds
the end of the sentence (EOS) against the reference's next word (its connective, "and", ",",
"then", ...), and against every word that starts a continuation in the training captions.

    python -m m2l_l2m.research.second_step M2L_RUN [SPLIT] [--own HYPOTHESES.jsonl]

If the model puts more probability on going on than on EOS but EOS is its single most likely word,
the search's choice of the most likely word ends the sentence (a mode of a spread distribution); if
EOS carries most of the probability, the model does not see that the motion goes on.

With ``--own`` (an ``m2l-eval`` folder's ``hypotheses.jsonl`` of the same run and split) the same
look is taken on the model's own rank-1 descriptions of the motions of several steps, at the end of
their first clause (the end of the sentence for one that names one step), apart for those that name
the steps in order and those that stop early: does the model's own wording lead it to end?
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import torch

CONTINUATIONS = ("and", "then", "afterwards", "finally")
JOINING = {*CONTINUATIONS, "first", "after", "he", "she", "the", "person"}  # "... afterwards the person turns"


def clause_starts(tokens: list[str]) -> list[int]:
    """The index of each step's clause start in ``tokens``: the first at 0, each later one at its
    kind word less the connective before it ("and then", "afterwards the person")."""
    from m2l_l2m.data.synthetic.language import KIND_LEXICON

    kinds = [i for i, t in enumerate(tokens) if t in KIND_LEXICON]
    starts = [0]
    for before, k in zip(kinds, kinds[1:]):
        start = k
        while start > before + 1 and tokens[start - 1] in JOINING:
            start -= 1
        starts.append(start)
    return starts


def first_clause_end(tokens: list[str]) -> int | None:
    """The index of the first token after the first step's clause (where the second kind word's
    clause begins, less its connective), or None for a sentence of one step."""
    starts = clause_starts(tokens)
    return starts[1] if len(starts) > 1 else None


def second_step(run: str, split: str = "test") -> dict[str, Any]:
    """Means over the split's references of motions of several steps, at the end of their first
    clause: ``p_eos``, ``p_next`` (the reference's next word), ``p_continue`` (any of
    :data:`CONTINUATIONS`), ``eos_top`` (the share where EOS is the most likely word) and
    ``continue_over_eos`` (the share where going on is likelier than ending)."""
    from m2l_l2m.data.text import EOS_ID
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    vocab = module.vocab
    continue_ids = [vocab.index[w] for w in CONTINUATIONS if w in vocab]
    rows: list[dict[str, float]] = []
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        with torch.no_grad():
            probs = module.model(batch.motion, batch.motion_lengths, batch.words[:, :-1]).softmax(-1)
        for b, motion_id in enumerate(batch.motion_ids):
            if not (dm.corpus.meta[position[motion_id]].get("synthetic") or {}).get("steps"):
                continue
            tokens = [vocab.words[i] for i in batch.words[b, 1 : int(batch.word_lengths[b]) - 1].tolist()]
            end = first_clause_end(tokens)
            if end is None:
                continue
            p = probs[b, end]  # the prediction of the token after tokens[:end]
            nxt = int(batch.words[b, end + 1])
            rows.append({"p_eos": float(p[EOS_ID]), "p_next": float(p[nxt]), "p_continue": float(p[continue_ids].sum()),
                         "eos_top": float(int(p.argmax()) == EOS_ID)})  # fmt: skip
    if not rows:
        raise ValueError(f"no reference of a motion of several steps in split {split!r}")
    out = {key: round(float(np.mean([r[key] for r in rows])), 4) for key in rows[0]}
    out["continue_over_eos"] = round(float(np.mean([r["p_continue"] > r["p_eos"] for r in rows])), 4)
    return {"split": split, "references": len(rows), **out}


def own_descriptions(run: str, hypotheses: str, split: str = "test") -> dict[str, Any]:
    """``{"in_order": {...}, "stopped": {...}}``: over the rank-1 descriptions (``hypotheses``, an
    ``m2l-eval`` hypotheses.jsonl) of the split's motions of several steps that name the steps in
    order, and of those that name fewer steps than the motion has, teacher-forced on the description
    itself: ``n``, ``p_eos`` and ``p_continue`` at the end of its first clause and
    ``continue_over_eos``."""
    from m2l_l2m.data.synthetic.language import read_steps
    from m2l_l2m.data.text import EOS_ID, SOS_ID, UNK_ID
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    vocab = module.vocab
    continue_ids = [vocab.index[w] for w in CONTINUATIONS if w in vocab]
    with open(hypotheses, encoding="utf-8") as f:
        rank1 = {row["id"]: row["hypotheses"][0]["text"] for row in map(json.loads, f)}
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    rows: dict[str, list[tuple[float, float]]] = {"in_order": [], "stopped": []}
    for batch in dm.eval_dataloader(split, "motions", shard=False):
        for b, motion_id in enumerate(batch.motion_ids):
            steps = (dm.corpus.meta[position[motion_id]].get("synthetic") or {}).get("steps")
            if not steps or motion_id not in rank1:
                continue
            tokens = rank1[motion_id].split()
            named = [s["kind"] for s in read_steps(rank1[motion_id])]
            key = "in_order" if named == [s["kind"] for s in steps] else "stopped" if len(named) < len(steps) else None
            if key is None:
                continue
            words = torch.tensor([[SOS_ID, *(vocab.index.get(t, UNK_ID) for t in tokens)]])
            n = int(batch.motion_lengths[b])
            with torch.no_grad():
                probs = module.model(batch.motion[b : b + 1, :n], batch.motion_lengths[b : b + 1], words).softmax(-1)[0]
            end = first_clause_end(tokens)
            p = probs[len(tokens) if end is None else end]
            rows[key].append((float(p[EOS_ID]), float(p[continue_ids].sum())))
    return {key: {"n": len(v), "p_eos": round(float(np.mean([e for e, _ in v])), 4) if v else None,
                  "p_continue": round(float(np.mean([c for _, c in v])), 4) if v else None,
                  "continue_over_eos": round(float(np.mean([c > e for e, c in v])), 4) if v else None}
            for key, v in rows.items()}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.second_step M2L_RUN [SPLIT] [--own HYPOTHESES.jsonl]"
    args = parse_arguments(argv, usage, (1, 2), options={"--own": (str, None)})
    if args is None:
        return 2
    if args.options["own"]:
        print(json.dumps(own_descriptions(args.positional[0], args.options["own"], *args.positional[1:]), indent=1))
        return 0
    print(json.dumps(second_step(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
