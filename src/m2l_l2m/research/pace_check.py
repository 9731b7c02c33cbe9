"""Does the token model move at the pace its sentence asks for? The period of each rank-1 motion's
cycle against its recording's, per kind and per speed word the sentence names.

    python -m m2l_l2m.research.pace_check <l2m_tokens run> [split] [--pace-scale F] [KEY=VALUE ...]

Periods come from :func:`~m2l_l2m.models.phases.motion_period` over the action
(:func:`~m2l_l2m.models.phases.action_span`): the same measure on both sides. A model that ignores
"slowly" writes the same period for slow, unnamed and fast sentences while the recordings' differ;
the mean |velocity| per kind (``m2l-eval``) then misses for the kinds whose test sentences lean
to one speed. With the pace input the pace head's own period (what the search paces an unnamed
sentence by) is set against the recording's too (``head_*``): a head that is wrong and a
decoder that does not follow it tell apart. ``--pace-scale F`` multiplies the pace head's period
by F before the search (the ``head_*`` columns show the scaled one): a decoder that follows its
pace input writes periods F times as long; ``KEY=VALUE`` overrides a generation setting
(``strategy=beam``, ``top_p=1.0``, ``repeat_penalty=0``...). Synthetic corpus only (the kinds are
the generator's).
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch

from m2l_l2m.metrics.motion_stats import RATE_HZ

NO_WORD = "-"
"""The speed of a sentence that names none."""
ALL_KINDS = "all"


def pace_table(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Records ``{"kind", "speed", "generated", "recorded"}`` and optionally ``"count"`` (periods
    in s, 0: no cycle; speed: the word's speed or :data:`NO_WORD`; count: whether the sentence
    names one, ``"named"`` or :data:`NO_WORD`, the default) -> one row per (kind, speed, count),
    sorted, with ``n``, the shares with a cycle (``generated_cyclic``, ``recorded_cyclic``), the
    median periods over those (``generated_s``, ``recorded_s``, None without any) and ``ratio``:
    the median of generated / recorded over the pairs where both have one (None without such a
    pair). A sentence that names a count is paced by it, not by the pace head."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        groups[(r["kind"], r["speed"], r.get("count", NO_WORD))].append(r)
    rows = []
    for (kind, speed, count), group in sorted(groups.items()):
        rec = np.array([r["recorded"] for r in group], dtype=float)
        row = {"kind": kind, "speed": speed, "count": count, "n": len(group), **_against(group, "generated", rec)}
        row["recorded_cyclic"], row["recorded_s"] = round(float((rec > 0).mean()), 3), _median(rec[rec > 0])
        if all(r.get("head") is not None for r in group):
            row.update(_against(group, "head", rec))
        rows.append(row)
    return rows


def _median(x: np.ndarray) -> float | None:
    return round(float(np.median(x)), 3) if len(x) else None


def _against(group: list[dict[str, Any]], key: str, rec: np.ndarray) -> dict[str, Any]:
    """The share of ``key``'s periods with a cycle, their median, and the median of key / recorded
    where both have one (``ratio`` for the generated motions, ``head_ratio`` for the head)."""
    x = np.array([r[key] for r in group], dtype=float)
    both = (x > 0) & (rec > 0)
    ratio = "ratio" if key == "generated" else f"{key}_ratio"
    return {f"{key}_cyclic": round(float((x > 0).mean()), 3), f"{key}_s": _median(x[x > 0]),
            ratio: _median(x[both] / rec[both])}  # fmt: skip


def periods(frames: torch.Tensor, lengths: torch.Tensor) -> list[float]:
    """Each motion's period in seconds (0: none) over its action: frames [B, T, F] (no flag)."""
    from m2l_l2m.models.phases import action_span, motion_period

    lengths = lengths.to(frames.device)
    return [float(p) / RATE_HZ for p in motion_period(frames, lengths, action_span(frames, lengths))]


def head_periods(module: Any, batch: Any) -> list[float] | None:
    """The period in seconds (0: no cycle) that the token model's pace head gives each sentence of
    ``batch``, what the search paces an unnamed sentence by (None: a model without the pace input)."""
    model = module.model
    if model.pace is None:
        return None
    with torch.no_grad():
        pace = model.predict(model.initial_state(batch.words, batch.word_lengths)[1])[3]
    seconds = pace[:, 1].exp() * module.tokenizer.cfg.stride / RATE_HZ
    return torch.where(pace[:, 0] > 0, seconds, torch.zeros_like(seconds)).tolist()


@contextmanager
def scaled_pace(model: Any, factor: float) -> Iterator[None]:
    """Within the block the token model's pace head gives periods ``factor`` times its own (what
    the search paces an unnamed sentence by); its other heads are unchanged."""
    if factor <= 0:
        raise ValueError(f"the pace scale must be > 0, got {factor}")
    original = model.predict

    def predict(context: torch.Tensor) -> tuple[torch.Tensor | None, ...]:
        posture, log_count, rests, pace = original(context)
        if pace is not None:
            pace = torch.stack([pace[:, 0], pace[:, 1] + math.log(factor)], dim=-1)
        return posture, log_count, rests, pace

    model.predict = predict
    try:
        yield
    finally:
        del model.predict  # the instance attribute: the class's method again


def pace_check(tokens_run: str, split: str = "test", pace_scale: float = 1.0,
               generation: dict[str, Any] | None = None) -> dict[str, Any]:  # fmt: skip
    """``{"split", "pace_scale", "generation", "rows": pace_table(...), "all_kinds": the same over
    all kinds, per speed word}`` for the rank-1 motions of a token run's sentences, with the pace
    head's periods times ``pace_scale`` and the ``generation`` overrides (None: the run's own)."""
    from m2l_l2m.data.synthetic import attributes
    from m2l_l2m.research.runs import load_synthetic_run
    from m2l_l2m.research.token_oracles import _variants

    module, dm, _ = load_synthetic_run(tokens_run)
    if generation:
        module.configure_generation(**generation)
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    records = []
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        with torch.no_grad(), scaled_pace(module.model, pace_scale):
            variants = _variants(module, batch)
            head = head_periods(module, batch)
        (gen, gen_lengths), (rec, rec_lengths) = variants["generated"], variants["recorded"]
        generated = periods(gen[..., :-1], gen_lengths)
        recorded = periods(rec[..., :-1], rec_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            named = attributes(batch.texts[i])
            records.append({"kind": dm.corpus.meta[position[motion_id]]["synthetic"]["kind"],
                            "speed": named["speed"] or NO_WORD, "count": "named" if named["count"] else NO_WORD,
                            "generated": generated[i], "recorded": recorded[i],
                            "head": None if head is None else head[i]})  # fmt: skip
    return {"split": split, "pace_scale": pace_scale, "generation": generation or {}, "rows": pace_table(records),
            "all_kinds": pace_table({**r, "kind": ALL_KINDS} for r in records)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.pace_check TOKENS_RUN [SPLIT] [--pace-scale F] [KEY=VALUE ...]"
    args = parse_arguments(argv, usage, (1, 2), options={"--pace-scale": (float, 1.0)}, settings=True)
    if args is None or args.options["pace_scale"] <= 0:
        if args is not None:
            print("the pace scale must be > 0", file=sys.stderr)
        return 2
    result = pace_check(*args.positional, pace_scale=args.options["pace_scale"], generation=args.settings)
    print(json.dumps(result, indent=1))
    print(f"{'kind':>10} {'speed':>6} {'count':>6} {'n':>4}  period generated / recorded (s)  ratio"
          "  cyclic gen / rec  pace head (s)  ratio")  # fmt: skip
    for r in result["rows"] + result["all_kinds"]:
        print(f"{r['kind']:>10} {r['speed']:>6} {r['count']:>6} {r['n']:4d}  {r['generated_s']!s:>8} / "
              f"{r['recorded_s']!s:<8}"
              f"  {r['ratio']!s:>6}  {r['generated_cyclic']:.2f} / {r['recorded_cyclic']:.2f}"
              f"  {r.get('head_s')!s:>13}  {r.get('head_ratio')!s:>5}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
