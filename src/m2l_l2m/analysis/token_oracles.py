"""Where the token model loses a sentence's kind and direction: its rank-1 motions described by a
root-block describer as generated, with the recorded motion's posture (mean frame) in place of the
predicted one, and the recorded motion's own codes under the predicted posture.

    python -m m2l_l2m.analysis.token_oracles <l2m_tokens run> <m2l_root run> [split]

If the recorded posture lifts the directions, the posture head loses them; if the recorded codes
do, the token decoder does. Synthetic corpus only (the truths are the generator's).
"""

from __future__ import annotations

import json
import sys
from typing import Any

import torch

from m2l_l2m.errors import UsageError


def token_oracles(tokens_run: str, describer_run: str, split: str = "test") -> dict[str, Any]:
    """{variant: semantic accuracy of the describer's rank-1 descriptions} for ``generated``,
    ``recorded_posture``, ``recorded_codes`` and ``recorded`` (the recordings themselves)."""
    from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
    from m2l_l2m.data.synthetic import semantic_accuracy
    from m2l_l2m.decoding.token_generate import search_tokens
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.lit.l2m_module import load_roundtrip_describer, reader_input
    from m2l_l2m.models.l2m_tokens import tokens_to_codes
    from m2l_l2m.models.tokenizer import Tokens

    module = load_module(resolve_checkpoint_path(tokens_run), "l2m").eval()
    describer = load_roundtrip_describer(resolve_checkpoint_path(describer_run))
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], {}, 64)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    texts: dict[str, list[str]] = {"generated": [], "recorded_posture": [], "recorded_codes": [], "recorded": []}
    truths = []
    tokenizer, stride = module.tokenizer, module.tokenizer.cfg.stride
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        truths += [dm.corpus.meta[position[m]].get("synthetic") for m in batch.motion_ids]
        if any(t is None for t in truths):
            raise UsageError("token_oracles needs the synthetic corpus: its motions carry their true kinds")
        with torch.no_grad():
            result, posture = search_tokens(module.model, batch.words, batch.word_lengths, module.generation_config)
            codes, counts = tokens_to_codes(result.tokens[:, 0], result.lengths[:, 0], result.finished[:, 0])
            recorded = tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)
            variants = {
                "generated": (Tokens(codes, counts, posture), counts * stride),
                "recorded_posture": (Tokens(codes, counts, recorded.posture), counts * stride),
                "recorded_codes": (Tokens(recorded.codes, recorded.counts, posture), recorded.counts * stride),
            }
            for name, (tokens, lengths) in variants.items():
                frames = module.decode_tokens(tokens)
                z = reader_input(frames, module.layout, module.norm, describer.layout, describer.norm)
                texts[name] += [r[0].text for r in describer.describe(z, lengths.clamp(min=1))]
            z = reader_input(batch.motion, module.layout, module.norm, describer.layout, describer.norm)
            texts["recorded"] += [r[0].text for r in describer.describe(z, batch.motion_lengths)]
    return {name: semantic_accuracy(t, truths) for name, t in texts.items()}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (2, 3):
        print("usage: python -m m2l_l2m.analysis.token_oracles TOKENS_RUN M2L_ROOT_RUN [SPLIT]", file=sys.stderr)
        return 2
    result = token_oracles(*args)
    print(json.dumps(result, indent=1))
    for name, a in result.items():
        print(f"{name:>17}: kind {a['kind']:.3f}, side {a['side']}, direction {a['direction']} "
              f"({a['direction_named']}), count {a['count']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
