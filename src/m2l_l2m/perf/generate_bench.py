"""``m2l bench generate``: motions per second of the mixture-density model's sampling beam search,
with FLOPs against the matmul peak (:mod:`m2l_l2m.perf.flops`): batched against one sentence at a
time; the candidates' mixture likelihood as one batched product against element-wise; and one
training step of the layer-normalised GRU, fused against gate by gate."""

from __future__ import annotations

import json
import time
from typing import Any

import torch

from m2l_l2m.decoding.config import MotionGenerationConfig
from m2l_l2m.decoding.generate import beam_generate
from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion
from m2l_l2m.models.mdn import joint_log_likelihood, sample_frames, samples_log_likelihood
from m2l_l2m.perf.flops import ceiling, efficiency, matmul_peak_gflops
from m2l_l2m.perf.timing import ceiling_line, timed

BENCH_SENTENCES = (
    "a person walks forward", "someone walks backwards slowly", "a person turns left", "a person turns around",
    "someone waves with the right hand", "a person waves with the left hand", "a person jumps forward",
    "a man runs in a circle", "the subject kicks with the left leg", "a person stirs with the right hand",
    "someone wipes a table with the left hand", "a person is pushed", "a man squats down",
    "a person walks to the left", "someone jogs forwards", "a human jumps backwards",
)  # fmt: skip


def bench_generate(
    batch: int = 16,
    beam: int = 5,
    samples: int = 10,
    steps: int = 70,
    single_items: int = 2,
    vocab_size: int = 1344,
    threads: int | None = None,
    seed: int = 0,
    compile_cells: bool = False,
    ckpt: str | None = None,
) -> dict[str, Any]:
    """Motions per second of batched sampling beam generation, and its parts' alternatives.

    Without ``ckpt``: a paper-size model with random weights on random sentences; every motion runs
    ``steps`` frames (the flag is kept on). With ``ckpt``: that language-to-motion checkpoint on
    ``batch`` sentences of :data:`BENCH_SENTENCES`, at most ``steps`` frames, ending as it decides.

    :param single_items: sentences generated one at a time.
    """
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    model, words, lengths = _inputs(ckpt, batch, vocab_size)
    batch = int(words.shape[0])
    cfg = MotionGenerationConfig(width=beam, samples=samples, max_length=steps, seed=seed)
    beam_generate(model, words[:2], lengths[:2], cfg.replace(max_length=3))  # warm-up
    generate = lambda: beam_generate(model, words, lengths, cfg)  # noqa: E731
    result, batched_s = timed(generate)
    peak = matmul_peak_gflops()
    flops, limits = ceiling(generate, batch, peak)
    n_single = min(single_items, batch)
    _, single_s = timed(
        lambda: [beam_generate(model, words[i : i + 1], lengths[i : i + 1], cfg) for i in range(n_single)]
    )
    items = batch / batched_s
    frames = float(result.lengths[:, 0].float().sum())  # of the best motions, as motions/s counts them
    return {
        "items_per_s": round(items, 2),
        **_likelihood_timing(model, words, lengths, cfg),
        "single_items_per_s": round(n_single / single_s, 3),
        "batching_speedup": round(items / (n_single / single_s), 1),
        "frames_per_s": round(frames / batched_s, 1),
        **efficiency(flops, batched_s, peak),
        **limits,
        "flops_per_item": int(flops / batch),
        "beam": beam,
        "samples": samples,
        "batch": batch,
        "threads": torch.get_num_threads(),
        "model": ckpt or "random paper-size",
        "motion_steps": steps,
        "mean_frames": round(frames / batch, 1),
        **_ln_gru_timing(min(steps, 70)),
        **(_compiled_timing(model, generate, batch, batched_s) if compile_cells else {}),
    }


def _ln_gru_timing(steps: int) -> dict[str, Any]:
    fused_s, plain_s = _bench_ln_gru_training_step(steps)
    return {"ln_gru_steps": steps, "ln_gru_train_step_s": round(fused_s, 3),
            "plain_ln_gru_train_step_s": round(plain_s, 3), "ln_gru_speedup": round(plain_s / fused_s, 2)}  # fmt: skip


def _inputs(ckpt: str | None, batch: int, vocab_size: int):  # noqa: ANN202
    """The model in eval mode, word ids [B, L] and lengths [B]: a random paper-size model (always
    active) on random sentences, or the checkpoint's model on ``batch`` of :data:`BENCH_SENTENCES`."""
    if ckpt is None:
        model = LanguageToMotion(L2MConfig(vocab_size=vocab_size)).eval()
        with torch.no_grad():
            model.decoder.head.linear.bias[-1] = 30.0  # always active: every motion is `steps` long
        return model, torch.randint(4, vocab_size, (batch, 8)), torch.full((batch,), 8)
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.motion import pad_words
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.lit.loading import load_module

    module = load_module(resolve_checkpoint_path(ckpt), "l2m")
    sentences = [BENCH_SENTENCES[i % len(BENCH_SENTENCES)] for i in range(batch)]
    ids, lengths = pad_words([module.vocab.encode(tokenize(s)) for s in sentences])
    return module.model.eval(), ids, lengths


@torch.no_grad()
def _likelihood_timing(
    model: LanguageToMotion, words: torch.Tensor, lengths: torch.Tensor, cfg: MotionGenerationConfig, repeats: int = 20
) -> dict[str, Any]:
    """One search step's candidates (B*W rows x S samples) scored by the batched product
    (:func:`~m2l_l2m.models.mdn.samples_log_likelihood`, what the search uses) and element-wise
    over samples x components x joints: seconds per step and whether both agree."""
    rows = words.shape[0] * cfg.width
    state = model.initial_state(words, lengths, max_steps=cfg.max_length).index_select(
        torch.arange(words.shape[0]).repeat_interleave(cfg.width)
    )
    params, _ = model.decoder.step(model.start_frames(rows, words.device), state)
    noise = torch.cat(
        [torch.rand(rows, cfg.samples, 2), torch.randn(rows, cfg.samples, model.cfg.step_features - 1)], -1
    )
    joints = sample_frames(params, noise)[..., :-1]
    product, product_s = timed(lambda: samples_log_likelihood(params, joints), repeats)
    direct, direct_s = timed(lambda: joint_log_likelihood(params.unsqueeze(1), joints), repeats)
    return {
        "likelihood_step_ms": round(product_s * 1e3, 3),
        "direct_likelihood_step_ms": round(direct_s * 1e3, 3),
        "likelihood_speedup": round(direct_s / product_s, 2),
        "same_likelihoods": bool(torch.allclose(product, direct, atol=1e-3, rtol=1e-4)),
    }


def _compiled_timing(model: LanguageToMotion, generate, batch: int, eager_s: float) -> dict[str, Any]:  # noqa: ANN001
    """The same search with the LN-GRU steps through torch.compile (compiled first, then timed)."""
    from m2l_l2m.models.gru import set_compiled

    set_compiled(model, True)
    try:
        started = time.perf_counter()
        generate()
        compile_s = time.perf_counter() - started
        _, compiled_s = timed(generate)
    finally:
        set_compiled(model, False)
    return {"compiled_items_per_s": round(batch / compiled_s, 2), "compile_s": round(compile_s, 1),
            "compile_speedup": round(eager_s / compiled_s, 2)}  # fmt: skip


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
        f"batched sampling beam generation of {result['model']} (W={result['beam']}, S={result['samples']}, "
        f"batch {result['batch']}, {result['threads']} threads, at most {result['motion_steps']} frames, "
        f"{result['mean_frames']} in the best on average): {result['items_per_s']:.2f} motions/s, "
        f"{result['frames_per_s']:.0f} frames/s; one sentence at a time: {result['single_items_per_s']:.3f} "
        f"motions/s (batched {result['batching_speedup']:.1f}x)\n"
        f"candidates' likelihood per step: {result['likelihood_step_ms']:.2f} ms as one product, "
        f"{result['direct_likelihood_step_ms']:.2f} ms element-wise ({result['likelihood_speedup']:.2f}x), "
        f"the same: {result['same_likelihoods']}\n"
        f"{result['flops_per_item'] / 1e9:.2f} GFLOP per motion; {result['achieved_gflops']:.1f} GFLOP/s against a "
        f"matmul peak of {result['peak_gflops']:.1f} ({result['peak_fraction']:.0%}); "
        f"{ceiling_line(result, 'motions')}\n"
        f"layer-normalised GRU training step (400 units, {result['ln_gru_steps']} steps, batch 64): fused "
        f"{result['ln_gru_train_step_s']:.3f} s, plain {result['plain_ln_gru_train_step_s']:.3f} s "
        f"({result['ln_gru_speedup']:.2f}x)"
        + (
            f"\ncompiled LN-GRU step: {result['compiled_items_per_s']:.2f} motions/s ({result['compile_speedup']:.2f}x "
            f"eager; compiling took {result['compile_s']:.0f} s)"
            if "compile_speedup" in result
            else ""
        )
    )
