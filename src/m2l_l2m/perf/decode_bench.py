"""``m2l bench decode``: descriptions per second of the beam searches, with FLOPs against the
matmul peak (:mod:`m2l_l2m.perf.flops`).

Four ways to decode the same motions, which must give the same hypotheses: the lean batched
search (what the models use), the plain batched search (every row at every step), the motions one
at a time through the lean search, and :func:`~m2l_l2m.decoding.describe.describe_many` (batched by
length, batches side by side: how ``m2l describe`` decodes).
"""

from __future__ import annotations

import json
from typing import Any

import torch

from m2l_l2m.data.motion import pad_motions
from m2l_l2m.decoding.beam_search import beam_search
from m2l_l2m.decoding.config import DescriptionConfig
from m2l_l2m.decoding.describe import beam_describe, describe_many, merge_beam_results
from m2l_l2m.decoding.lean_beam_search import lean_beam_search
from m2l_l2m.decoding.search import BeamResult
from m2l_l2m.errors import UsageError
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.perf.flops import ceiling, efficiency, matmul_peak_gflops
from m2l_l2m.perf.timing import ceiling_line, timed


def same_tokens(a: torch.Tensor, b: torch.Tensor) -> bool:
    """Equal token histories [..., L] once both are padded (with PAD, 0) to the same length."""
    steps = max(a.shape[-1], b.shape[-1])
    pad = lambda t: torch.nn.functional.pad(t, (0, steps - t.shape[-1]))  # noqa: E731
    return bool(torch.equal(pad(a), pad(b)))


def same_hypotheses(a: BeamResult, b: BeamResult) -> bool:
    """Identical hypotheses: the same tokens, lengths and end flags, scores within float noise."""
    return bool(torch.equal(a.tokens, b.tokens) and torch.equal(a.lengths, b.lengths)
                and torch.equal(a.finished, b.finished) and torch.allclose(a.scores, b.scores, atol=1e-4))  # fmt: skip


def bench_decode(
    batch: int = 128,
    beam: int = 5,
    steps: int = 70,
    max_length: int = 30,
    single_items: int = 8,
    vocab_size: int = 1344,
    threads: int | None = None,
    seed: int = 0,
    repeats: int = 5,
    ckpt: str | None = None,
    motions: str | None = None,
    limit: int = 512,
    workers: int | None = None,
) -> dict[str, Any]:
    """The four decodings' descriptions per second (batch by batch, in the order given), with the
    FLOPs of a lean run and the matmul peak.

    Without ``ckpt``: a random paper-size model on random motions of ``steps`` steps (hypotheses
    rarely end, so every search runs ``max_length`` steps). With ``ckpt``: that motion-to-language
    checkpoint on the motions of ``motions`` (an MMM file, or a release folder or zip; at most
    ``limit``), in batches of ``batch``, where hypotheses end as the model decides.

    :param single_items: motions of the first batch decoded one at a time.
    :param repeats: batched runs; the median time counts.
    """
    model, features = _inputs(ckpt, motions, limit, batch, steps, vocab_size, threads, seed)
    batches = [pad_motions(features[i : i + batch]) for i in range(0, len(features), batch)]
    n, cfg = len(features), DescriptionConfig(width=beam, max_length=max_length)
    beam_describe(model, *(x[:4] for x in batches[0]), cfg)  # warm-up

    def run(search=lean_beam_search) -> list[BeamResult]:  # noqa: ANN001
        return [beam_describe(model, m, lengths, cfg, search) for m, lengths in batches]

    lean, lean_s = timed(run, repeats)
    plain, plain_s = timed(lambda: run(beam_search), repeats)
    many = _describe_many_timing(model, features, len(batches), batch, cfg, workers, repeats,
                                 merge_beam_results(lean), lean_s)  # fmt: skip
    motion, lengths = batches[0]
    n_single = min(single_items, int(motion.shape[0]))
    singles, single_s = timed(
        lambda: [beam_describe(model, motion[i : i + 1], lengths[i : i + 1], cfg) for i in range(n_single)]
    )
    peak = matmul_peak_gflops()
    flops, limits = ceiling(run, n, peak)  # one untimed run: FLOPs and the products alone
    items = n / lean_s
    return {
        "items_per_s": round(items, 1),
        "plain_items_per_s": round(n / plain_s, 1),
        "lean_speedup": round(plain_s / lean_s, 2),
        **many,
        "single_items_per_s": round(n_single / single_s, 2),
        "batching_speedup": round(items / (n_single / single_s), 1),
        **_efficiency(flops, lean_s, peak, limits, n),
        **_shape(lean, batches, beam, batch, ckpt, steps, max_length),
        "same_hypotheses": all(same_hypotheses(a, b) for a, b in zip(lean, plain))
        and same_tokens(lean[0].tokens[:n_single], merge_beam_results(singles).tokens),
    }


def _describe_many_timing(model: MotionToLanguage, features: list[torch.Tensor], n_batches: int, batch: int,
                          cfg: DescriptionConfig, workers: int | None, repeats: int, lean: BeamResult,
                          lean_s: float) -> dict[str, Any]:  # fmt: skip
    """describe_many on the same motions (with half batches where there is one batch only, so that
    its workers have work): its speed, batch, workers, and whether it gives the lean search's hypotheses."""
    many_batch = batch if n_batches > 1 else max(1, batch // 2)
    many, many_s = timed(lambda: describe_many(model, features, many_batch, cfg, workers=workers), repeats)
    return {"many_items_per_s": round(len(features) / many_s, 1), "many_speedup": round(lean_s / many_s, 2),
            "many_batch": many_batch, "many_workers": workers or torch.get_num_threads(),
            "many_same_hypotheses": same_hypotheses(lean, many)}  # fmt: skip


def _efficiency(flops: int, seconds: float, peak: float, limits: dict[str, Any], n: int) -> dict[str, Any]:
    """The lean run's FLOPs against the matmul peak, and what its products alone allow."""
    return {
        "items_per_s_per_peak_gflops": round(n / seconds / peak, 2),
        **efficiency(flops, seconds, peak),
        **limits,
        "ceiling_items_per_s_per_peak_gflops": round(limits["ceiling_items_per_s"] / peak, 2),
        "flops_per_item": int(flops / n),
    }


def _shape(lean: list[BeamResult], batches: list, beam: int, batch: int, ckpt: str | None, steps: int,
           max_length: int) -> dict[str, Any]:  # fmt: skip
    """What was decoded: the model, the batches, the motions' and descriptions' lengths."""
    n = sum(int(x.shape[0]) for _, x in batches)
    return {
        "beam": beam,
        "batch": batch,
        "items": n,
        "model": ckpt or "random paper-size",
        "threads": torch.get_num_threads(),
        "motion_steps": steps if ckpt is None else round(float(sum(x.sum() for _, x in batches)) / n, 1),
        "max_length": max_length,
        "decoded_steps": max(int(r.tokens.shape[-1]) for r in lean),
        "mean_words": round(float(sum(r.lengths[:, 0].sum() for r in lean)) / n, 1),
    }


def _inputs(ckpt: str | None, motions: str | None, limit: int, batch: int, steps: int, vocab_size: int,
            threads: int | None, seed: int):  # noqa: ANN202  # fmt: skip
    """The model in eval mode and its motions, [T_i, J] each: random ones for a random paper-size
    model, or the checkpoint's model and ``motions`` (preprocessed as ``m2l describe`` does), in
    the order of the files; torch's threads and seed set first."""
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    if ckpt is None:
        return MotionToLanguage(M2LConfig(vocab_size=vocab_size)).eval(), list(torch.randn(batch, steps, 44))
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.inputs import checkpoint_model_input, iter_motion_inputs
    from m2l_l2m.lit.loading import load_module

    if motions is None:
        raise UsageError("--ckpt needs --motions: an MMM file, or a KIT-ML release folder or zip")
    module = load_module(resolve_checkpoint_path(ckpt), "m2l")
    features = []
    for item in iter_motion_inputs(motions, on_error="skip"):
        features.append(torch.from_numpy(checkpoint_model_input(item, module.hparams.data_state, module.norm)))
        if len(features) >= limit:
            break
    if not features:
        raise UsageError(f"{motions}: no motion could be read")
    return module.model.eval(), features


def print_decode_bench(result: dict[str, Any], as_json: bool) -> None:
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
        f"one motion at a time: {result['single_items_per_s']:.2f} descriptions/s "
        f"(batched lean {result['batching_speedup']:.1f}x); identical hypotheses: {result['same_hypotheses']}\n"
        f"{result['flops_per_item'] / 1e6:.1f} MFLOP per description; {result['achieved_gflops']:.1f} GFLOP/s "
        f"against a matmul peak of {result['peak_gflops']:.1f} ({result['peak_fraction']:.0%}); "
        f"{result['items_per_s_per_peak_gflops']:.2f} descriptions/s per GFLOP/s of peak\n"
        f"{ceiling_line(result, 'descriptions')} ({result['ceiling_items_per_s_per_peak_gflops']:.2f} per GFLOP/s)"
    )
