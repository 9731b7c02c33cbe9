"""Where the token model loses a sentence's kind, direction and count: its rank-1 motions described
by a root-block describer as generated, with the recording's posture (mean frame) in place of the
predicted one, with the recording's own codes under the predicted posture, and generated at the
recording's own number of codes (``recorded_length``); beside each, how often the cycle counter
reads the count its sentence names (``repeats``, over the sentences that name one).

    python -m m2l_l2m.research.token_oracles <l2m_tokens run> <m2l_root run> [split]

If the recorded posture lifts the directions, the posture head loses them; if the recorded codes
do, the token decoder does; if the recorded length lifts the repeats, the duration head loses
them. Synthetic corpus only (the truths are the generator's).
"""

from __future__ import annotations

import json
import sys
from typing import Any

import torch

from m2l_l2m.errors import UsageError


def token_oracles(tokens_run: str, describer_run: str, split: str = "test") -> dict[str, Any]:
    """{variant: the describer's semantic accuracy on its rank-1 motions, ``repeats`` (see
    :func:`repeat_summary`), and the mean |velocity| per kind against the split's recordings
    (``velocity_ratio``, generated / recorded, and ``velocity_within_25pct``, the share of kinds)} for
    ``generated``, ``recorded_posture``, ``recorded_codes``, ``recorded_length`` and ``recorded``
    (the recordings themselves)."""
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.synthetic import attributes, semantic_accuracy
    from m2l_l2m.evaluation.kind_judging import recorded_motions
    from m2l_l2m.lit.l2m_module import load_roundtrip_describer, reader_input
    from m2l_l2m.metrics.motion_stats import compare_by_kind
    from m2l_l2m.research.runs import load_synthetic_run

    module, dm, counter = load_synthetic_run(tokens_run)
    describer = load_roundtrip_describer(resolve_checkpoint_path(describer_run))
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    texts: dict[str, list[str]] = {name: [] for name in VARIANTS}
    pairs: dict[str, list[tuple[int, int]]] = {name: [] for name in VARIANTS}  # (named, read)
    motions: dict[str, list] = {name: [] for name in VARIANTS}
    truths = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        batch_truths = [dm.corpus.meta[position[m]].get("synthetic") for m in batch.motion_ids]
        if any(t is None for t in batch_truths):
            raise UsageError("token_oracles needs the synthetic corpus: its motions carry their true kinds")
        truths += batch_truths
        named = [attributes(text)["count"] for text in batch.texts]
        kinds = [t["kind"] for t in batch_truths]
        with torch.no_grad():
            for name, (frames, lengths) in _variants(module, batch).items():
                z = reader_input(frames, module.layout, module.norm, describer.layout, describer.norm)
                texts[name] += [r[0].text for r in describer.describe(z, lengths.clamp(min=1))]
                motions[name] += [frames[i, : max(1, int(n)), :-1].cpu().numpy() for i, n in enumerate(lengths)]
                for i, count in enumerate(named):
                    if count is not None and kinds[i] in counter.rules:
                        motion = frames[i, : max(1, int(lengths[i])), :-1].cpu().numpy()
                        pairs[name].append((count, counter.count(motion, kinds[i])))
    recorded, recorded_kinds = recorded_motions(dm, split)
    kinds = [t["kind"] for t in truths]
    out = {}
    for name in VARIANTS:
        out[name] = semantic_accuracy(texts[name], truths)
        out[name].update(repeat_summary(pairs[name]))
        by_kind = compare_by_kind(motions[name], kinds, recorded, recorded_kinds)
        out[name]["velocity_within_25pct"] = by_kind["all"]["kinds_within_25pct"]["mean_abs_velocity"]
        out[name]["velocity_ratio"] = {k: round(v["ratio"]["mean_abs_velocity"], 3)
                                       for k, v in sorted(by_kind.items()) if k != "all"}  # fmt: skip
    return out


def repeat_summary(pairs: list[tuple[int, int]]) -> dict[str, Any]:
    """From (named, read) counts: ``repeats`` (share read right, None without pairs),
    ``repeats_named`` (pairs), ``repeats_bias`` (mean read - named) and ``repeats_confusion``
    ({named: {read: motions}})."""
    confusion: dict[int, dict[int, int]] = {}
    for named, read in pairs:
        row = confusion.setdefault(named, {})
        row[read] = row.get(read, 0) + 1
    return {
        "repeats": sum(n == r for n, r in pairs) / len(pairs) if pairs else None,
        "repeats_named": len(pairs),
        "repeats_bias": sum(r - n for n, r in pairs) / len(pairs) if pairs else None,
        "repeats_confusion": {n: dict(sorted(row.items())) for n, row in sorted(confusion.items())},
    }


VARIANTS = ("generated", "recorded_posture", "recorded_codes", "recorded_length", "recorded")


def _variants(module: Any, batch: Any) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
    """{variant: (z-scored frames [B, T, F+1] with the active flag, lengths [B])} of one batch."""
    from m2l_l2m.decoding.token_generate import search_tokens
    from m2l_l2m.models.l2m_tokens import tokens_to_codes

    tokenizer, stride, cfg = module.tokenizer, module.tokenizer.cfg.stride, module.generation_config
    recorded = tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)

    def rank1(**kwargs: Any) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        result, posture = search_tokens(module.model, batch.words, batch.word_lengths, cfg, **kwargs)
        return (*tokens_to_codes(result.tokens[:, 0], result.lengths[:, 0], result.finished[:, 0]), posture)

    codes, counts, posture = rank1()
    fixed_codes, fixed_counts, _ = rank1(codes=recorded.counts)
    statistics = tokenizer.statistics(recorded)  # the recording's posture (and spread)
    tokens = {
        "generated": tokenizer.tokens_with(codes, counts, posture),
        "recorded_posture": tokenizer.tokens_with(codes, counts, statistics),
        "recorded_codes": tokenizer.tokens_with(recorded.codes, recorded.counts, posture),
        "recorded_length": tokenizer.tokens_with(fixed_codes, fixed_counts, posture),
    }
    out = {name: (module.decode_tokens(t), t.counts * stride) for name, t in tokens.items()}
    out["recorded"] = (batch.motion, batch.motion_lengths)
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.token_oracles TOKENS_RUN M2L_ROOT_RUN [SPLIT]", (2, 3))
    if args is None:
        return 2
    result = token_oracles(*args.positional)
    print(json.dumps(result, indent=1))
    for name, a in result.items():
        print(f"{name:>17}: kind {a['kind']:.3f}, side {a['side']}, direction {a['direction']} "
              f"({a['direction_named']}), repeats {a['repeats']} ({a['repeats_named']}, "
              f"read - named {a['repeats_bias']}, named: read {a['repeats_confusion']}), "
              f"velocity within 25 % {a['velocity_within_25pct']:.3f} {a['velocity_ratio']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
