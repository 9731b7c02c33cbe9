"""Is the right motion among a language-to-motion run's W ranked motions, and would a describer pick
it? For each sentence of a motion of several steps of a split, each of the W generated motions is
read by the step reader (fit on the corpus's recorded training motions) against the steps the
sentence names: the share right at each rank, the share with any rank right (the ceiling of
every choice among the W), and the share right when the W are re-ranked by a describer's log
probability of the sentence given the motion (teacher-forced, the noisy channel's score).

    python -m m2l_l2m.research.step_ranks L2M_RUN M2L_RUN [SPLIT]

The step reader scores and never chooses: the re-ranking reads the describer only, a model of its
own (a choice by the step reader would be the scorer reading its own answer).
"""

from __future__ import annotations

import json
from typing import Any

import torch


def rank_figures(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """``rows``: ``{"held_out": bool, "right": [W] bools, "scores": [W] floats}`` per sentence ->
    per order group (``seen``, ``held_out``): ``{"n", "by_rank": [W] shares, "any": share with a
    rank right, "reranked": share right at the rank of the highest score}`` (None shares where
    ``n`` is 0)."""
    figures = {}
    for group, held_out in (("seen", False), ("held_out", True)):
        part = [r for r in rows if r["held_out"] == held_out]
        n = len(part)
        if n == 0:
            figures[group] = {"n": 0, "by_rank": [], "any": None, "reranked": None}
            continue
        width = min(len(r["right"]) for r in part)
        best = [max(range(len(r["scores"])), key=r["scores"].__getitem__) for r in part]
        figures[group] = {
            "n": n,
            "by_rank": [round(sum(r["right"][w] for r in part) / n, 4) for w in range(width)],
            "any": round(sum(any(r["right"]) for r in part) / n, 4),
            "reranked": round(sum(r["right"][b] for r, b in zip(part, best)) / n, 4),
        }
    return figures


def sentence_log_probs(describer: Any, motions: torch.Tensor, lengths: torch.Tensor, text: str) -> torch.Tensor:
    """log P(``text`` | motion) [N] under ``describer`` (an M2L module) for ``motions`` [N, T, F+1]
    as it reads them (z-scored under its norm, flag last) with ``lengths`` [N]: the sum over the
    sentence's words and EOS of their teacher-forced log probabilities."""
    from m2l_l2m.data.text import tokenize

    ids = torch.tensor(describer.vocab.encode(tokenize(text)), device=motions.device)
    words = ids.unsqueeze(0).expand(motions.shape[0], -1)
    with torch.no_grad():
        logits, _ = describer.model.teacher_forced(motions, lengths, words[:, :-1])
    chosen = torch.log_softmax(logits, dim=-1).gather(-1, words[:, 1:].unsqueeze(-1)).squeeze(-1)
    return chosen.sum(dim=-1)


def step_ranks(run: str, describer_run: str, split: str = "val") -> dict[str, Any]:
    """:func:`rank_figures` of ``run``'s W motions of each sentence of several steps of ``split``,
    re-ranked by ``describer_run``'s :func:`sentence_log_probs`; with ``split``."""
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.lit.l2m_module import reader_input
    from m2l_l2m.research.runs import load_describer, load_generator
    from m2l_l2m.research.step_generation import generated_step_sentences

    module, dm = load_generator(run)
    describer, _ = load_describer(describer_run)
    reader = train_step_reader(dm)
    rows = []
    for sentence, frames, lengths, text in generated_step_sentences(module, dm, split):
        lengths = lengths.clamp(min=1)
        right = [reader.read(frames[w, : int(n), :-1].cpu().numpy()) == sentence.named for w, n in enumerate(lengths)]
        motions = reader_input(frames, module.layout, module.norm, describer.layout, describer.norm)
        scores = sentence_log_probs(describer, motions.to(describer.device), lengths.cpu(), text)
        rows.append({"held_out": sentence.held_out, "right": right, "scores": scores.tolist()})
    return {"split": split, **rank_figures(rows)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.step_ranks L2M_RUN M2L_RUN [SPLIT]", (2, 3))
    if args is None:
        return 2
    print(json.dumps(step_ranks(*args.positional), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
