"""Does the token model repeat its codes more than its recordings do, and does a kind it writes too
slowly use slower codes or the right ones too often in a row? Per kind, the rank-1 code sequences
of the split's sentences against the tokenizer's codes of the split's recorded motions: the share
of codes that repeat the one before, the share of distinct codes, the number of codes, the share of
its code pairs (a code and the next) that the training split's recorded code sequences hold (a
sequence made of transitions the recordings never make decodes to frames the tokenizer's decoder
has to blend), how much of its codes' distribution the training recordings of its group share
(a kind written with codes its training recordings seldom use), and the joints' movement of the
decoded motions against the recordings' (the tokenizer's reconstructions' beside it: the ceiling).

    python -m m2l_l2m.research.code_repeats <l2m_tokens run> [split] [--by-speed] [KEY=VALUE ...]

``--by-speed`` groups by kind and by the speed of the recording (``walk fast``) instead of by
kind: the sentence of a generated motion names that speed or none.

KEY=VALUE are generation settings (``repeat_penalty=2.0``, ``top_p=0.9``). The movement is the mean
|frame difference| over the joint angles in z units per 10 Hz step, so each joint weighs alike (the
velocity rows of ``m2l-eval`` weigh them otherwise). Synthetic corpus only (the kinds are the
generator's).
"""

from __future__ import annotations

import sys
from collections import Counter, defaultdict
from collections.abc import Iterable
from typing import Any

import numpy as np
import torch

from m2l_l2m.research.runs import load_generator, parse_arguments
from m2l_l2m.research.still_roots import pair_by_kind

Pairs = set[tuple[int, int]]


def sequence_records(codes: torch.Tensor, counts: torch.Tensor, known: Pairs | None = None) -> list[dict[str, float]]:
    """Codes [B, N] with [B] counts -> per sequence ``{"repeats", "distinct", "codes"}``: the share
    of its codes after the first that equal the one before (0 for one code), the share of distinct
    codes, and its number of codes; with ``known`` (code pairs) also ``"seen"``, the share of its
    consecutive pairs among them (1 for one code: no pair to miss)."""
    records = []
    for row, n in zip(codes.tolist(), counts.tolist()):
        real = row[:n]
        pairs = list(zip(real, real[1:]))
        repeats = sum(a == b for a, b in pairs) / len(pairs) if pairs else 0.0
        record = {"repeats": repeats, "distinct": len(set(real)) / n, "codes": float(n)}
        if known is not None:
            record["seen"] = sum(p in known for p in pairs) / len(pairs) if pairs else 1.0
        records.append(record)
    return records


def code_pairs(codes: torch.Tensor, counts: torch.Tensor) -> Pairs:
    """Codes [B, N] with [B] counts -> the set of (code, next code) pairs over the real codes."""
    return {pair for row, n in zip(codes.tolist(), counts.tolist()) for pair in zip(row[:n], row[1:n])}


def code_counts(codes: torch.Tensor, counts: torch.Tensor) -> Counter[int]:
    """Codes [B, N] with [B] counts -> how often each code occurs among the real codes."""
    return Counter(code for row, n in zip(codes.tolist(), counts.tolist()) for code in row[:n])


def histogram_overlap(a: Counter[int], b: Counter[int]) -> float | None:
    """The intersection of two code distributions: sum over codes of min(a share, b share), 1 for
    the same distribution, 0 for disjoint codes; None where either is empty."""
    total_a, total_b = sum(a.values()), sum(b.values())
    if not total_a or not total_b:
        return None
    return round(sum(min(n / total_a, b[code] / total_b) for code, n in a.items()), 3)


def joint_movement(frames: torch.Tensor, lengths: torch.Tensor, joints: int) -> list[float]:
    """Frames [B, T, F] with [B] lengths -> per motion the mean |frame difference| of its first
    ``joints`` columns over its real frames (0 for a motion of one frame)."""
    return [float(frames[i, :n, :joints].diff(dim=0).abs().mean()) if n > 1 else 0.0
            for i, n in enumerate(lengths.tolist())]  # fmt: skip


def repeat_table(generated: Iterable[tuple[str, dict[str, float]]], recorded: Iterable[tuple[str, dict[str, float]]]
                 ) -> list[dict[str, Any]]:  # fmt: skip
    """(kind, record) pairs -> one row per kind, sorted. A generated record holds
    :func:`sequence_records`' keys and ``movement``; a recorded one also ``rebuilt`` (the movement
    of its reconstruction) beside ``movement`` (the recording's). Per kind: ``n_generated``,
    ``n_recorded``, the means ``{repeats,distinct,codes[,seen]}_{generated,recorded}`` (``seen``
    where the records hold it), and
    ``movement_ratio`` / ``rebuilt_ratio`` (generated / recorded and reconstructed / recorded; None
    where a side is empty or the recordings do not move)."""
    rows = []
    for kind, gen, rec in pair_by_kind(generated, recorded):
        row: dict[str, Any] = {"kind": kind, "n_generated": len(gen), "n_recorded": len(rec)}
        for key in ("repeats", "distinct", "codes", "seen"):
            for side, records in (("generated", gen), ("recorded", rec)):
                values = [r[key] for r in records if key in r]
                if key != "seen" or values:
                    row[f"{key}_{side}"] = round(float(np.mean(values)), 3) if values else None
        real = float(np.mean([r["movement"] for r in rec])) if rec else 0.0
        for name, records, key in (("movement_ratio", gen, "movement"), ("rebuilt_ratio", rec, "rebuilt")):
            row[name] = round(float(np.mean([r[key] for r in records])) / real, 3) if records and real > 0 else None
        rows.append(row)
    return rows


def code_repeats(tokens_run: str, split: str = "test", by_speed: bool = False, **generation: Any) -> dict[str, Any]:
    """``{"split", "generation", "rows": repeat_table(...)}`` for a token run's rank-1 sequences of
    the split's sentences (with ``generation`` overriding its settings) and the split's recordings,
    grouped by kind (``by_speed``: by kind and speed, ``"walk fast"``); each row also holds
    ``overlap_generated`` / ``overlap_recorded``: :func:`histogram_overlap` of the group's pooled
    codes with those of the group's training recordings."""
    from m2l_l2m.decoding.token_generate import search_tokens
    from m2l_l2m.models.l2m_tokens import tokens_to_codes

    module, dm = load_generator(tokens_run)
    cfg = module.generation_config.replace(**generation)
    group_of = {m: _group(meta["synthetic"], by_speed) for m, meta in zip(dm.corpus.motion_ids, dm.corpus.meta)}
    joints, tokenizer = len(module.layout.joints), module.tokenizer
    stride = tokenizer.cfg.stride
    generated, recorded = [], []
    known: Pairs = set()
    pooled: dict[str, dict[str, Counter[int]]] = defaultdict(lambda: defaultdict(Counter))  # side -> group -> codes
    with torch.no_grad():
        for batch in dm.eval_dataloader("train", "motions", shard=False):
            tokens = tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)
            known |= code_pairs(tokens.codes, tokens.counts)
            _pool(pooled["training"], batch.motion_ids, group_of, tokens.codes, tokens.counts)
        for batch in dm.eval_dataloader(split, "annotations", shard=False):
            result, posture = search_tokens(module.model, batch.words, batch.word_lengths, cfg)
            codes, counts = tokens_to_codes(result.tokens[:, 0], result.lengths[:, 0], result.finished[:, 0])
            frames = tokenizer.decode(tokenizer.tokens_with(codes, counts, posture))
            moved = joint_movement(frames, counts * stride, joints)
            _pool(pooled["generated"], batch.motion_ids, group_of, codes, counts)
            for m, record, movement in zip(batch.motion_ids, sequence_records(codes, counts, known), moved):
                generated.append((group_of[m], {**record, "movement": movement}))
        for batch in dm.eval_dataloader(split, "motions", shard=False):
            frames = batch.motion[..., :-1]  # the active flag is not the tokenizer's
            tokens = tokenizer.encode(frames, batch.motion_lengths)
            rebuilt = joint_movement(tokenizer.decode(tokens), tokens.counts * stride, joints)
            real = joint_movement(frames, batch.motion_lengths, joints)
            records = sequence_records(tokens.codes, tokens.counts, known)
            _pool(pooled["recorded"], batch.motion_ids, group_of, tokens.codes, tokens.counts)
            for m, record, movement, again in zip(batch.motion_ids, records, real, rebuilt):
                recorded.append((group_of[m], {**record, "movement": movement, "rebuilt": again}))
    rows = repeat_table(generated, recorded)
    for row in rows:
        for side in ("generated", "recorded"):
            row[f"overlap_{side}"] = histogram_overlap(pooled[side][row["kind"]], pooled["training"][row["kind"]])
    return {"split": split, "generation": generation, "rows": rows}


def _group(truth: dict[str, Any], by_speed: bool) -> str:
    """A recording's group: its kind, or its kind and speed (``"walk fast"``)."""
    return f"{truth['kind']} {truth['speed']}" if by_speed else truth["kind"]


def _pool(into: dict[str, Counter[int]], motion_ids: list[str], group_of: dict[str, str],
          codes: torch.Tensor, counts: torch.Tensor) -> None:  # fmt: skip
    """Adds each sequence's real codes (codes [B, N], counts [B]) to its motion's group."""
    for i, m in enumerate(motion_ids):
        into[group_of[m]].update(code_counts(codes[i : i + 1], counts[i : i + 1]))


def main(argv: list[str] | None = None) -> int:
    args = parse_arguments(argv, "python -m m2l_l2m.research.code_repeats TOKENS_RUN [SPLIT] [--by-speed] "
                           "[KEY=VALUE ...]", (1, 2), flags=("--by-speed",), settings=True)  # fmt: skip
    if args is None:
        return 2
    by_speed = "by_speed" in args.flags
    result = code_repeats(*args.positional, by_speed=by_speed, **args.settings)
    print(
        f"{result['split']}: rank-1 code sequences of its sentences against its recorded motions' codes"
        + (f" ({', '.join(f'{k}={v}' for k, v in result['generation'].items())})" if result["generation"] else "")
    )
    print(
        f"| {'kind and speed' if by_speed else 'kind'} | sentences | motions | repeats, generated / recorded "
        "| distinct | codes | pairs seen in training | codes shared with training | joints' movement, "
        "generated / recorded | reconstructed / recorded |\n|---|---:|---:|---|---|---|---|---|---:|---:|"
    )
    for r in result["rows"]:
        print(
            f"| {r['kind']} | {r['n_generated']} | {r['n_recorded']} | {r['repeats_generated']} / "
            f"{r['repeats_recorded']} | {r['distinct_generated']} / {r['distinct_recorded']} | "
            f"{r['codes_generated']} / {r['codes_recorded']} | {r['seen_generated']} / {r['seen_recorded']} | "
            f"{r['overlap_generated']} / {r['overlap_recorded']} | {r['movement_ratio']} | {r['rebuilt_ratio']} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
