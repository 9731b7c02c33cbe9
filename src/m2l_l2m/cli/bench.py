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


def bench_generate(
    batch: int = 16,
    beam: int = 5,
    samples: int = 10,
    steps: int = 70,
    reference_items: int = 2,
    vocab_size: int = 1344,
    threads: int | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Motions per second of batched sampling beam generation (paper-size model, random weights)
    against the per-example implementation; every motion runs ``steps`` steps (the flag is kept on).

    Also times one training step (forward and backward) of a paper-size layer-normalised GRU decoder
    layer over ``steps`` steps against a plain step-by-step, gate-by-gate implementation.
    """
    from m2l_l2m.decoding.generate import beam_generate
    from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion

    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    model = LanguageToMotion(L2MConfig(vocab_size=vocab_size)).eval()
    with torch.no_grad():
        model.decoder.head.linear.bias[-1] = 30.0  # always active: every motion is `steps` long
    words = torch.randint(4, vocab_size, (batch, 8))
    lengths = torch.full((batch,), 8)
    beam_generate(model, words[:2], lengths[:2], beam, samples, 3)  # warm-up
    started = time.perf_counter()
    beam_generate(model, words, lengths, beam, samples, steps, seed=seed)
    batched_s = time.perf_counter() - started
    n_ref = min(reference_items, batch)
    started = time.perf_counter()
    beam_generate(model, words[:n_ref], lengths[:n_ref], beam, samples, steps, seed=seed, reference=True)
    reference_s = time.perf_counter() - started
    items, ref_items = batch / batched_s, n_ref / reference_s
    fused_s, plain_s = _bench_ln_gru_training_step(steps)
    return {
        "items_per_s": round(items, 2),
        "reference_items_per_s": round(ref_items, 3),
        "ratio": round(items / ref_items, 1),
        "frames_per_s": round(items * steps, 1),
        "beam": beam,
        "samples": samples,
        "batch": batch,
        "threads": torch.get_num_threads(),
        "motion_steps": steps,
        "ln_gru_train_step_s": round(fused_s, 3),
        "plain_ln_gru_train_step_s": round(plain_s, 3),
        "ln_gru_speedup": round(plain_s / fused_s, 2),
    }


def _bench_ln_gru_training_step(
    steps: int, batch: int = 64, input_size: int = 173, hidden: int = 400
) -> tuple[float, float]:
    """Seconds for forward + backward of one layer-normalised GRU layer: fused vs gate by gate."""
    from torch.nn import functional as F

    from m2l_l2m.models.gru import LayerNormGRUCell

    cell = LayerNormGRUCell(input_size, hidden)
    x = torch.randn(batch, steps, input_size)

    def plain() -> torch.Tensor:
        h = x.new_zeros(batch, hidden)
        outputs = []
        for t in range(steps):
            gates = []
            for g in range(3):
                rows = slice(g * hidden, (g + 1) * hidden)
                gi = F.layer_norm(
                    x[:, t] @ cell.weight_ih[rows].t(), (hidden,), cell.ln_ih_weight[g], cell.ln_ih_bias[g]
                )
                gh = F.layer_norm(h @ cell.weight_hh[rows].t(), (hidden,), cell.ln_hh_weight[g], cell.ln_hh_bias[g])
                gates.append((gi, gh))
            r = torch.sigmoid(gates[0][0] + gates[0][1])
            z = torch.sigmoid(gates[1][0] + gates[1][1])
            n = torch.tanh(gates[2][0] + r * gates[2][1])
            h = (1 - z) * n + z * h
            outputs.append(h)
        return torch.stack(outputs, 1)

    def timed(fn) -> float:  # noqa: ANN001
        best = float("inf")
        for _ in range(3):
            cell.zero_grad()
            started = time.perf_counter()
            fn().square().mean().backward()
            best = min(best, time.perf_counter() - started)
        return best

    return timed(lambda: cell(x)[0]), timed(plain)


def print_generate_bench(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    print(
        f"batched sampling beam generation (W={result['beam']}, S={result['samples']}, batch {result['batch']}, "
        f"{result['threads']} threads, {result['motion_steps']} steps): {result['items_per_s']:.2f} motions/s, "
        f"{result['frames_per_s']:.0f} frames/s\n"
        f"per-example implementation: {result['reference_items_per_s']:.3f} motions/s; ratio {result['ratio']:.1f}x\n"
        f"layer-normalised GRU training step (400 units, {result['motion_steps']} steps, batch 64): fused "
        f"{result['ln_gru_train_step_s']:.3f} s, plain {result['plain_ln_gru_train_step_s']:.3f} s "
        f"({result['ln_gru_speedup']:.2f}x)"
    )
