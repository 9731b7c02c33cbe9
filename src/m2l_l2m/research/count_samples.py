"""How the token decoder misses a count when it is given the recording's length: the cycle counter
on every one of the W samples of each sentence that names a count, generated at the recording's
own number of codes.

    python -m m2l_l2m.research.count_samples <l2m_tokens run> [split] [strategy]

If the W samples disagree, the decoder has no firm count (sampling noise); if they agree on a
wrong one, it paces the sentence wrongly (a systematic error per sentence). ``split`` train tells
fitting from generalising. Synthetic corpus only.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections import Counter
from typing import Any

import torch


def count_samples(tokens_run: str, split: str = "test", strategy: str | None = None) -> dict[str, Any]:
    """Per sentence that names a count: ``{"text", "kind", "named", "recorded", "samples"}`` (the
    counter on the recording and on the W samples, best first) under ``sentences``, and the shares:
    ``rank1`` (rank 1 right), ``any`` (one of the W right), ``agree`` (all W read alike) and
    ``spread`` ({max - min of the W reads: sentences})."""
    from m2l_l2m.data.synthetic import attributes
    from m2l_l2m.decoding.token_generate import search_tokens
    from m2l_l2m.models.l2m_tokens import tokens_to_codes
    from m2l_l2m.research.runs import load_synthetic_run

    module, dm, counter = load_synthetic_run(tokens_run)
    cfg = module.generation_config if strategy is None else dataclasses.replace(module.generation_config,
                                                                                  strategy=strategy)  # fmt: skip
    stride, position = module.tokenizer.cfg.stride, {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    sentences = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        kinds = [dm.corpus.meta[position[m]]["synthetic"]["kind"] for m in batch.motion_ids]
        recorded = module.tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)
        with torch.no_grad():
            result, posture = search_tokens(module.model, batch.words, batch.word_lengths, cfg, codes=recorded.counts)
            b, w, steps = result.tokens.shape
            codes, counts = tokens_to_codes(result.tokens.reshape(b * w, steps), result.lengths.reshape(-1),
                                            result.finished.reshape(-1))  # fmt: skip
            rows = None if posture is None else posture.repeat_interleave(w, 0)
            frames = module.decode_tokens(module.tokenizer.tokens_with(codes, counts, rows))
        for i, text in enumerate(batch.texts):
            named = attributes(text)["count"]
            if named is None or kinds[i] not in counter.rules:
                continue
            reads = [counter.count(frames[i * w + k, : int(counts[i * w + k]) * stride, :-1].cpu().numpy(), kinds[i])
                     for k in range(w)]  # fmt: skip
            own = counter.count(batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy(), kinds[i])
            sentences.append({"text": text, "kind": kinds[i], "named": named, "recorded": own, "samples": reads})
    return {"split": split, "strategy": cfg.strategy, "n": len(sentences), **sample_shares(sentences),
            "sentences": sentences}  # fmt: skip


def sample_shares(sentences: list[dict[str, Any]]) -> dict[str, Any]:
    """``rank1``, ``any``, ``agree`` (None without sentences) and ``spread`` of :func:`count_samples`."""
    n = len(sentences)
    share = lambda hits: sum(hits) / n if n else None  # noqa: E731
    spread = Counter(max(s["samples"]) - min(s["samples"]) for s in sentences)
    return {"rank1": share(s["samples"][0] == s["named"] for s in sentences),
            "any": share(s["named"] in s["samples"] for s in sentences),
            "agree": share(len(set(s["samples"])) == 1 for s in sentences),
            "spread": dict(sorted(spread.items()))}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.count_samples TOKENS_RUN [SPLIT] [beam|sample]", (1, 3))
    if args is None:
        return 2
    result = count_samples(*args.positional)
    for s in result["sentences"]:
        print(f"{s['kind']:>10} named {s['named']} recording {s['recorded']} samples {s['samples']}  | {s['text']}")
    print(json.dumps({k: v for k, v in result.items() if k != "sentences"}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
