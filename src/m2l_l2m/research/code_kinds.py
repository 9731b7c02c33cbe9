"""Does the tokenizer keep the kinds apart, or does the token model mix them? Per kind of one action,
the independent judge (the random forest fit on the corpus's recorded training motions) on three
versions of a split: the recorded motions, their tokenizer reconstructions (encoded to codes and
decoded again: what the codes can say), and the token model's rank-1 motions of the sentences of
those motions; beside each share, the kind most often named instead. With a root block, also the
reconstructions' joint angles alone, by a judge fit on the recordings' joint angles: where these
keep a kind that the whole reconstruction loses, its root block misleads the judge.

    python -m m2l_l2m.research.code_kinds L2M_TOKENS_RUN|TOKENIZER_RUN [SPLIT] [KEY=VALUE ...]

``KEY=VALUE``: the token model's generation settings (``rank=consensus``, ``top_p=0.5``, ...).

A tokenizer run gives the recorded and reconstructed sides alone (a tokenizer is judged before a
token model is trained on it). Where the reconstructions keep a kind the judge knows and the
generated motions lose it, the token model writes the wrong codes; where the reconstructions lose
it too, the codebook cannot say it.
Synthetic corpus only (the kinds are the generator's).
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from typing import Any

import numpy as np
import torch

SIDES = ("recorded", "rebuilt", "rebuilt_joints", "generated")


def kind_rows(judged: dict[str, list[tuple[str, str]]]) -> list[dict[str, Any]]:
    """``{side: [(true kind, judged kind)]}`` (:data:`SIDES`) -> one row per true kind, sorted:
    ``{"kind", "<side>": share judged right, "<side>_n", "<side>_instead": the kind most often named
    instead (None where none is wrong)}`` for each side that has the kind (None shares where not)."""
    tallies: dict[str, dict[str, Counter[str]]] = defaultdict(lambda: defaultdict(Counter))
    for side, pairs in judged.items():
        for truth, named in pairs:
            tallies[truth][side][named] += 1
    rows = []
    for kind in sorted(tallies):
        row: dict[str, Any] = {"kind": kind}
        for side in SIDES:
            counts = tallies[kind][side]
            n = sum(counts.values())
            wrong = [(c, k) for k, c in counts.items() if k != kind]
            row[side] = round(counts[kind] / n, 3) if n else None
            row[f"{side}_n"] = n
            row[f"{side}_instead"] = max(wrong)[1] if wrong else None
        rows.append(row)
    return rows


def code_kinds(tokens_run: str, split: str = "test", settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """``{"split", "rows": kind_rows(...), "mean": {side: mean over kinds}}`` for the motions of one
    action of ``split`` of the run's corpus; ``tokens_run`` a token model's run (generating with
    ``settings``), or a tokenizer's (then no ``generated`` side)."""
    from m2l_l2m.evaluation.kind_judging import train_kind_judge
    from m2l_l2m.research.runs import load_run, run_tokenizer

    module, dm = load_run(tokens_run)
    generates = hasattr(module, "generate")
    if generates and settings:
        module.configure_generation(**settings)
    judge, tokenizer = train_kind_judge(dm), run_tokenizer(module)
    joints = len(module.layout.joints)
    joints_judge = train_kind_judge(dm, columns=joints) if module.layout.has_root else None
    kind_of = {m: meta["synthetic"]["kind"] for m, meta in zip(dm.corpus.motion_ids, dm.corpus.meta)}
    judged: dict[str, list[tuple[str, str]]] = {side: [] for side in SIDES}
    with torch.no_grad():
        for batch in dm.eval_dataloader(split, "motions", shard=False):
            frames, lengths = batch.motion[..., :-1], batch.motion_lengths
            tokens = tokenizer.encode(frames, lengths)
            rebuilt, rebuilt_lengths = tokenizer.decode(tokens), tokens.counts * tokenizer.cfg.stride
            for side, motions, n in (("recorded", frames, lengths), ("rebuilt", rebuilt, rebuilt_lengths)):
                _judge_batch(judged[side], judge, batch.motion_ids, kind_of, motions, n)
            if joints_judge is not None:
                _judge_batch(judged["rebuilt_joints"], joints_judge, batch.motion_ids, kind_of,
                             rebuilt[..., :joints], rebuilt_lengths)  # fmt: skip
        for batch in dm.eval_dataloader(split, "annotations", shard=False) if generates else []:
            result = module.generate(batch.words, batch.word_lengths)
            motions, n = result.frames[:, 0, :, :-1], result.lengths[:, 0]
            _judge_batch(judged["generated"], judge, batch.motion_ids, kind_of, motions, n)
    rows = kind_rows(judged)
    mean = {side: _mean([r[side] for r in rows]) for side in SIDES}
    return {"split": split, "rows": rows, "mean": mean}


def _judge_batch(into: list[tuple[str, str]], judge: Any, motion_ids: list[str], kind_of: dict[str, str],
                 motions: torch.Tensor, lengths: torch.Tensor) -> None:  # fmt: skip
    """Adds (true kind, judged kind) for each motion [T, F] of one action of a batch [B, T, F]."""
    from m2l_l2m.evaluation.kind_judging import is_one_action

    keep = [i for i, m in enumerate(motion_ids) if is_one_action(kind_of[m])]
    if not keep:
        return
    pieces = [motions[i, : max(int(lengths[i]), 1)].cpu().numpy() for i in keep]
    into.extend(zip([kind_of[motion_ids[i]] for i in keep], judge.predict(pieces)))


def _mean(values: list[float | None]) -> float | None:
    real = [v for v in values if v is not None]
    return round(float(np.mean(real)), 3) if real else None


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.code_kinds L2M_TOKENS_RUN|TOKENIZER_RUN [SPLIT] [KEY=VALUE ...]"
    args = parse_arguments(argv, usage, (1, 2), settings=True)
    if args is None:
        return 2
    result = code_kinds(*args.positional, settings=args.settings)
    print(f"{result['split']}: the judge on recorded motions of one action, their reconstructions, the rank-1 motions")
    print("| kind | recorded | reconstructed | its joint angles alone | generated | generated instead |\n"
          "|---|---:|---:|---:|---:|---|")  # fmt: skip
    for r in result["rows"]:
        print(f"| {r['kind']} | {r['recorded']} | {r['rebuilt']} (instead {r['rebuilt_instead']}) | "
              f"{r['rebuilt_joints']} | {r['generated']} | {r['generated_instead']} |")  # fmt: skip
    print(json.dumps(result["mean"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
