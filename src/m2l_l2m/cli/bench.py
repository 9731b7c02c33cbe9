"""``m2l bench decode``: batched beam decoding against the per-example implementation."""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import torch

from m2l_l2m.decoding.describe import beam_describe
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage


def bench_decode(
    batch: int = 128,
    beam: int = 5,
    steps: int = 70,
    max_length: int = 30,
    reference_items: int = 8,
    vocab_size: int = 1344,
    threads: int | None = None,
    seed: int = 0,
    repeats: int = 5,
) -> dict[str, Any]:
    """Descriptions per second of both implementations on the same random paper-size model and motions.

    :param steps: motion length at 10 Hz (70: a typical 7 s KIT-ML motion).
    :param repeats: batched runs; the median time counts (the per-example run is long enough once).
    """
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    model = MotionToLanguage(M2LConfig(vocab_size=vocab_size)).eval()
    motion = torch.randn(batch, steps, 45)
    lengths = torch.full((batch,), steps)
    beam_describe(model, motion[:4], lengths[:4], beam, max_length)  # warm-up
    times = []
    for _ in range(max(1, repeats)):
        started = time.perf_counter()
        batched = beam_describe(model, motion, lengths, beam, max_length)
        times.append(time.perf_counter() - started)
    batched_s = statistics.median(times)
    n_ref = min(reference_items, batch)
    started = time.perf_counter()
    reference = beam_describe(model, motion[:n_ref], lengths[:n_ref], beam, max_length, reference=True)
    reference_s = time.perf_counter() - started
    same = bool(torch.equal(batched.tokens[:n_ref], reference.tokens))
    items, ref_items = batch / batched_s, n_ref / reference_s
    return {
        "items_per_s": round(items, 1),
        "reference_items_per_s": round(ref_items, 2),
        "ratio": round(items / ref_items, 1),
        "beam": beam,
        "batch": batch,
        "threads": torch.get_num_threads(),
        "motion_steps": steps,
        "max_length": max_length,
        "decoded_steps": int(batched.tokens.shape[-1]),
        "same_hypotheses": same,
    }


def print_bench(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    print(
        f"batched beam search (W={result['beam']}, batch {result['batch']}, {result['threads']} threads, "
        f"motions of {result['motion_steps']} steps, {result['decoded_steps']} decoding steps): "
        f"{result['items_per_s']:.1f} descriptions/s\n"
        f"per-example implementation: {result['reference_items_per_s']:.2f} descriptions/s\n"
        f"ratio: {result['ratio']:.1f}x; identical hypotheses: {result['same_hypotheses']}"
    )
