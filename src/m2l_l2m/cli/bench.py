"""``m2l bench decode|generate``: beam decoding and generation, with FLOPs against the matmul peak
(:mod:`m2l_l2m.perf.flops`); ``m2l bench train`` is :mod:`m2l_l2m.perf.train_bench`."""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import torch

from m2l_l2m.data.motion import pad_motions
from m2l_l2m.decoding.describe import beam_describe, describe_many, merge_beam_results
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.perf.flops import ceiling, efficiency, matmul_peak_gflops


def _timed(fn, repeats: int) -> tuple[Any, float]:  # noqa: ANN001
    """(the last result, the median seconds) of ``repeats`` runs of ``fn``."""
    times, result = [], None
    for _ in range(max(1, repeats)):
        started = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - started)
    return result, statistics.median(times)


def _same_tokens(a: torch.Tensor, b: torch.Tensor) -> bool:
    """Equal token histories [..., L] once both are padded (with PAD, 0) to the same length."""
    steps = max(a.shape[-1], b.shape[-1])
    pad = lambda t: torch.nn.functional.pad(t, (0, steps - t.shape[-1]))  # noqa: E731
    return bool(torch.equal(pad(a), pad(b)))


def _same(a, b) -> bool:  # noqa: ANN001
    """Identical hypotheses: the same tokens, lengths and end flags, scores within float noise."""
    return bool(torch.equal(a.tokens, b.tokens) and torch.equal(a.lengths, b.lengths)
                and torch.equal(a.finished, b.finished) and torch.allclose(a.scores, b.scores, atol=1e-4))  # fmt: skip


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
    ckpt: str | None = None,
    motions: str | None = None,
    limit: int = 512,
    workers: int | None = None,
) -> dict[str, Any]:
    """Descriptions per second of the lean batched search, the plain batched search (every row at
    every step) and the per-example implementation, batch by batch in the order given, with the
    FLOPs of a lean run and the matmul peak; and of :func:`describe_many` (the motions batched by
    length, ``workers`` batches side by side: how ``m2l describe`` decodes), on the same motions.

    Without ``ckpt``: a random paper-size model on random motions of ``steps`` steps (hypotheses
    rarely end, so every search runs ``max_length`` steps). With ``ckpt``: that motion-to-language
    checkpoint on the motions of ``motions`` (an MMM file, or a release folder or zip; at most
    ``limit``), in batches of ``batch``, where hypotheses end as the model decides.

    :param repeats: batched runs; the median time counts (the per-example run is long enough once).
    """
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    if ckpt is None:
        model = MotionToLanguage(M2LConfig(vocab_size=vocab_size)).eval()
        features = list(torch.randn(batch, steps, 44))
    else:
        model, features = _checkpoint_features(ckpt, motions, limit)
    batches = [pad_motions(features[i : i + batch]) for i in range(0, len(features), batch)]
    n = len(features)
    beam_describe(model, *(x[:4] for x in batches[0]), beam, max_length)  # warm-up

    def run(lean: bool) -> list:
        return [beam_describe(model, m, lengths, beam, max_length, lean=lean) for m, lengths in batches]

    lean, lean_s = _timed(lambda: run(True), repeats)
    plain, plain_s = _timed(lambda: run(False), repeats)
    # describe_many with half batches where there is one batch only, so that its workers have work
    many_batch = batch if len(batches) > 1 else max(1, batch // 2)
    many, many_s = _timed(lambda: describe_many(model, features, many_batch, beam, max_length, workers=workers),
                          repeats)  # fmt: skip
    motion, lengths = batches[0]
    n_ref = min(reference_items, int(motion.shape[0]))
    started = time.perf_counter()
    reference = beam_describe(model, motion[:n_ref], lengths[:n_ref], beam, max_length, reference=True)
    reference_s = time.perf_counter() - started
    peak = matmul_peak_gflops()
    flops, limit = ceiling(lambda: run(True), n, peak)  # one untimed run: FLOPs and the products alone
    items, ref_items = n / lean_s, n_ref / reference_s
    return {
        "items_per_s": round(items, 1),
        "plain_items_per_s": round(n / plain_s, 1),
        "lean_speedup": round(plain_s / lean_s, 2),
        "many_items_per_s": round(n / many_s, 1),
        "many_speedup": round(lean_s / many_s, 2),
        "many_batch": many_batch,
        "many_workers": workers or torch.get_num_threads(),
        "many_same_hypotheses": _same(merge_beam_results(lean), many),
        "reference_items_per_s": round(ref_items, 2),
        "ratio": round(items / ref_items, 1),
        "items_per_s_per_peak_gflops": round(items / peak, 2),
        **efficiency(flops, lean_s, peak),
        **limit,
        "ceiling_items_per_s_per_peak_gflops": round(limit["ceiling_items_per_s"] / peak, 2),
        "flops_per_item": int(flops / n),
        "beam": beam,
        "batch": batch,
        "items": n,
        "model": ckpt or "random paper-size",
        "threads": torch.get_num_threads(),
        "motion_steps": steps if ckpt is None else round(float(sum(x.sum() for _, x in batches)) / n, 1),
        "max_length": max_length,
        "decoded_steps": max(int(r.tokens.shape[-1]) for r in lean),
        "mean_words": round(float(sum(r.lengths[:, 0].sum() for r in lean)) / n, 1),
        "same_hypotheses": all(_same(a, b) for a, b in zip(lean, plain))
        and _same_tokens(lean[0].tokens[:n_ref], reference.tokens),
    }


def _checkpoint_features(ckpt: str, motions: str | None, limit: int):  # noqa: ANN202
    """The checkpoint's model and its inputs of ``motions`` (preprocessed as ``m2l describe`` does),
    [T_i, J] each, in the order of the files."""
    from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
    from m2l_l2m.data.inputs import checkpoint_downsampling, iter_motion_inputs, model_input

    if motions is None:
        raise ValueError("--ckpt needs --motions: an MMM file, or a KIT-ML release folder or zip")
    module = load_module(resolve_checkpoint_path(ckpt), "m2l")
    state = module.hparams.data_state
    factor, offset = checkpoint_downsampling(state["data_config"])
    features = []
    for item in iter_motion_inputs(motions, on_error="skip"):
        features.append(torch.from_numpy(model_input(item, module.layout, module.norm, factor, offset)))
        if len(features) >= limit:
            break
    if not features:
        raise ValueError(f"{motions}: no motion could be read")
    return module.model.eval(), features


def print_bench(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    print(
        f"batched beam search of {result['model']} (W={result['beam']}, batch {result['batch']}, "
        f"{result['items']} motions of {result['motion_steps']} steps, {result['threads']} threads, at most "
        f"{result['decoded_steps']} decoding steps, {result['mean_words']} words in the best): "
        f"{result['items_per_s']:.1f} descriptions/s lean, {result['plain_items_per_s']:.1f} plain "
        f"({result['lean_speedup']:.2f}x); batched by length, {result['many_workers']} batches of "
        f"{result['many_batch']} side by side (describe_many): {result['many_items_per_s']:.1f} "
        f"({result['many_speedup']:.2f}x lean), identical: {result['many_same_hypotheses']}\n"
        f"per-example implementation: {result['reference_items_per_s']:.2f} descriptions/s "
        f"(batched lean {result['ratio']:.1f}x); identical hypotheses: {result['same_hypotheses']}\n"
        f"{result['flops_per_item'] / 1e6:.1f} MFLOP per description; {result['achieved_gflops']:.1f} GFLOP/s "
        f"against a matmul peak of {result['peak_gflops']:.1f} ({result['peak_fraction']:.0%}); "
        f"{result['items_per_s_per_peak_gflops']:.2f} descriptions/s per GFLOP/s of peak\n"
        f"{_ceiling_line(result, 'descriptions')} ({result['ceiling_items_per_s_per_peak_gflops']:.2f} per GFLOP/s)"
    )


def _ceiling_line(result: dict[str, Any], items: str) -> str:
    return (f"its {result['products']} products alone: {result['products_s']:.3f} s, {result['products_gflops']:.1f} "
            f"GFLOP/s ({result['products_peak_fraction']:.0%} of peak), at most {result['ceiling_items_per_s']:.1f} "
            f"{items}/s")  # fmt: skip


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
    reference_items: int = 2,
    vocab_size: int = 1344,
    threads: int | None = None,
    seed: int = 0,
    compile_cells: bool = False,
    ckpt: str | None = None,
) -> dict[str, Any]:
    """Motions per second of batched sampling beam generation against the per-example
    implementation, and against the same batched search scoring candidates element-wise
    (``likelihood="direct"``, the search before the batched product; identical motions).

    Without ``ckpt``: a paper-size model with random weights on random sentences; every motion runs
    ``steps`` frames (the flag is kept on). With ``ckpt``: that language-to-motion checkpoint on
    ``batch`` sentences of :data:`BENCH_SENTENCES`, at most ``steps`` frames, ending as it decides.

    Also times one training step (forward and backward) of a paper-size layer-normalised GRU decoder
    layer over ``steps`` steps against a plain step-by-step, gate-by-gate implementation.
    """
    from m2l_l2m.decoding.generate import beam_generate
    from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion

    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    if ckpt is None:
        model = LanguageToMotion(L2MConfig(vocab_size=vocab_size)).eval()
        with torch.no_grad():
            model.decoder.head.linear.bias[-1] = 30.0  # always active: every motion is `steps` long
        words = torch.randint(4, vocab_size, (batch, 8))
        lengths = torch.full((batch,), 8)
    else:
        model, words, lengths = _checkpoint_sentences(ckpt, batch)
        batch = int(words.shape[0])
    beam_generate(model, words[:2], lengths[:2], beam, samples, 3)  # warm-up

    def generate(**kwargs: Any):  # noqa: ANN202
        return beam_generate(model, words, lengths, beam, samples, steps, seed=seed, **kwargs)

    started = time.perf_counter()
    result = generate()
    batched_s = time.perf_counter() - started
    started = time.perf_counter()
    direct = generate(likelihood="direct")
    direct_s = time.perf_counter() - started
    peak = matmul_peak_gflops()
    flops, limit = ceiling(generate, batch, peak)
    n_ref = min(reference_items, batch)
    started = time.perf_counter()
    beam_generate(model, words[:n_ref], lengths[:n_ref], beam, samples, steps, seed=seed, reference=True)
    reference_s = time.perf_counter() - started
    items, ref_items = batch / batched_s, n_ref / reference_s
    frames = float(result.lengths[:, 0].float().sum())  # of the best motions, as motions/s counts them
    ln_gru_steps = min(steps, 70)
    fused_s, plain_s = _bench_ln_gru_training_step(ln_gru_steps)
    compiled = {}
    if compile_cells:  # the same search with the compiled LN-GRU step, compiled first
        from m2l_l2m.models.gru import set_compiled

        set_compiled(model, True)
        started = time.perf_counter()
        beam_generate(model, words, lengths, beam, samples, 3, seed=seed)
        compile_s = time.perf_counter() - started
        started = time.perf_counter()
        generate()
        compiled_s = time.perf_counter() - started
        set_compiled(model, False)
        compiled = {"compiled_items_per_s": round(batch / compiled_s, 2), "compile_s": round(compile_s, 1),
                    "compile_speedup": round(batched_s / compiled_s, 2)}  # fmt: skip
    return {
        "items_per_s": round(items, 2),
        "direct_items_per_s": round(batch / direct_s, 2),
        "likelihood_speedup": round(direct_s / batched_s, 2),
        "same_motions": bool(torch.equal(result.frames, direct.frames) and torch.equal(result.lengths, direct.lengths)),
        "reference_items_per_s": round(ref_items, 3),
        "ratio": round(items / ref_items, 1),
        "frames_per_s": round(frames / batched_s, 1),
        **efficiency(flops, batched_s, peak),
        **limit,
        "flops_per_item": int(flops / batch),
        "beam": beam,
        "samples": samples,
        "batch": batch,
        "threads": torch.get_num_threads(),
        "model": ckpt or "random paper-size",
        "motion_steps": steps,
        "mean_frames": round(frames / batch, 1),
        "ln_gru_steps": ln_gru_steps,
        "ln_gru_train_step_s": round(fused_s, 3),
        "plain_ln_gru_train_step_s": round(plain_s, 3),
        "ln_gru_speedup": round(plain_s / fused_s, 2),
        **compiled,
    }


def _checkpoint_sentences(ckpt: str, batch: int):  # noqa: ANN202
    """The checkpoint's model and ``batch`` of the benchmark's sentences as its word ids [B, L] and lengths [B]."""
    from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
    from m2l_l2m.data.motion import pad_words
    from m2l_l2m.data.text import tokenize

    module = load_module(resolve_checkpoint_path(ckpt), "l2m")
    sentences = [BENCH_SENTENCES[i % len(BENCH_SENTENCES)] for i in range(batch)]
    ids, lengths = pad_words([module.vocab.encode(tokenize(s)) for s in sentences])
    return module.model.eval(), ids, lengths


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
        f"{result['frames_per_s']:.0f} frames/s; candidates scored element-wise: "
        f"{result['direct_items_per_s']:.2f} ({result['likelihood_speedup']:.2f}x), the same motions: "
        f"{result['same_motions']}\n"
        f"per-example implementation: {result['reference_items_per_s']:.3f} motions/s; ratio {result['ratio']:.1f}x\n"
        f"{result['flops_per_item'] / 1e9:.2f} GFLOP per motion; {result['achieved_gflops']:.1f} GFLOP/s against a "
        f"matmul peak of {result['peak_gflops']:.1f} ({result['peak_fraction']:.0%}); "
        f"{_ceiling_line(result, 'motions')}\n"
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
