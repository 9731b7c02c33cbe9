"""Where does a describer with attention look while it describes a motion of several steps?
Teacher-forced on the references of the split's motions of several steps, each word's attention
weights over the motion's 10 Hz frames are summed over the frame spans of the motion's steps (the
meta's spans, at 100 Hz).

    python -m m2l_l2m.research.step_attention M2L_RUN [SPLIT]

Three figures, means over the references:

- ``own_step``: the attention a word of step k's clause puts on step k's frames, against
  ``own_step_chance`` (the share of the motion's frames that step k spans): is the attention
  aligned with the steps?
- ``later_at_end``: where the first step's clause ends (where the model chooses between EOS and
  going on), the attention on the frames of the later steps only (not also the first's);
- ``later_covered``: the same summed over every word of the first clause and divided by its words
  (how much of the later steps the decoder has looked at before it may end).

If ``own_step`` is well above chance the attention follows the steps, and a decoder that knows how
much of the motion its attention has covered (coverage, Tu et al. 2016) could see that the motion
goes on.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np


def span_masses(weights: np.ndarray, spans: list[tuple[int, int]], factor: int = 10) -> np.ndarray:
    """Attention rows [L, T] over 10 Hz frames -> [L, S]: each row's weight on each step's frames
    (frame i is the recording's frame ``i * factor``; a span [a, b) at 100 Hz keeps frames with
    ``a <= i * factor < b``; spans may overlap where steps blend)."""
    frames = np.arange(weights.shape[1]) * factor
    return np.stack([weights[:, (frames >= a) & (frames < b)].sum(axis=1) for a, b in spans], axis=1)


def reference_figures(weights: np.ndarray, tokens: list[str], spans: list[tuple[int, int]],
                      length: int, factor: int = 10) -> dict[str, float] | None:  # fmt: skip
    """The three figures of one reference: ``weights`` [L, T] (row r while predicting token r),
    ``tokens`` without SOS/EOS, ``spans`` the motion's steps at 100 Hz, ``length`` its 10 Hz frames;
    None where the caption does not name as many steps as the motion has."""
    from m2l_l2m.research.second_step import clause_starts

    starts = clause_starts(tokens)
    if len(starts) != len(spans) or len(starts) < 2:
        return None
    mass = span_masses(weights[: len(tokens)], spans, factor)
    frames = np.arange(length) * factor
    share = [float(((frames >= a) & (frames < b)).mean()) for a, b in spans]
    bounds = [*starts, len(tokens)]
    own = [float(mass[r, k]) for k in range(len(spans)) for r in range(bounds[k], bounds[k + 1])]
    chance = [share[k] for k in range(len(spans)) for _ in range(bounds[k], bounds[k + 1])]
    later = weights[:, : len(frames)][:, frames >= spans[0][1]].sum(axis=1)  # past the first step's end
    end = starts[1]
    return {"own_step": float(np.mean(own)), "own_step_chance": float(np.mean(chance)),
            "later_at_end": float(later[end]), "later_covered": float(later[:end].mean())}  # fmt: skip


def step_attention(run: str, split: str = "test") -> dict[str, Any]:
    """Means of :func:`reference_figures` over the split's references of motions of several steps."""
    from m2l_l2m.research.runs import load_describer

    module, dm = load_describer(run)
    vocab, factor = module.vocab, dm.factor
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    rows: list[dict[str, float]] = []
    skipped = 0
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        weights = module.model.attention_weights(batch.motion, batch.motion_lengths, batch.words[:, :-1])
        for b, motion_id in enumerate(batch.motion_ids):
            steps = (dm.corpus.meta[position[motion_id]].get("synthetic") or {}).get("steps")
            if not steps:
                continue
            tokens = [vocab.words[i] for i in batch.words[b, 1 : int(batch.word_lengths[b]) - 1].tolist()]
            spans = [tuple(s["span"]) for s in steps]
            row = reference_figures(weights[b].numpy(), tokens, spans, int(batch.motion_lengths[b]), factor)
            if row is None:
                skipped += 1
            else:
                rows.append(row)
    if not rows:
        raise ValueError(f"no reference of a motion of several steps in split {split!r}")
    out = {key: round(float(np.mean([r[key] for r in rows])), 4) for key in rows[0]}
    return {"split": split, "references": len(rows), "skipped (steps not all named)": skipped, **out}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.step_attention M2L_RUN [SPLIT]", (1, 2))
    if args is None:
        return 2
    print(json.dumps(step_attention(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
