"""``m2l bench train``: full training steps at paper size on batches with KIT-ML's length distribution.

A step is what the trainer runs: the LightningModule's loss (teacher forcing), backward and a NAdam
step. Batches are drawn from the lengths of the ``kit`` preset (:func:`preset_lengths`: 3,911
motions at 10 Hz, sentences from the synthetic grammar), either shuffled (``random``) or from
length buckets (``bucketed``, as ``data.bucket_by_length=true``); random ids and motions fill them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from m2l_l2m.data.joints import KITML_JOINTS
from m2l_l2m.data.synthetic.release import preset_lengths
from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID, SPECIAL_TOKENS
from m2l_l2m.models.gru import set_compiled
from m2l_l2m.perf.flops import ceiling, efficiency, matmul_peak_gflops

KITML_TRAIN_SAMPLES = round(6187 * 10 * 0.8)  # annotations x down-sampling offsets x training share
PAPER_EPOCHS = 100
MAX_STEPS = 300  # the paper's 30 s filter, at 10 Hz


def _module(task: str, vocab_size: int):  # noqa: ANN202
    data_state = {
        "vocab": [*SPECIAL_TOKENS, *(f"w{i}" for i in range(vocab_size - len(SPECIAL_TOKENS)))],
        "norm": {"mean": [0.0] * len(KITML_JOINTS), "std": [1.0] * len(KITML_JOINTS)},
        "joints": list(KITML_JOINTS),
    }
    if task == "m2l":
        from m2l_l2m.lit.m2l_module import M2LModule

        return M2LModule(data_state)
    from m2l_l2m.lit.l2m_module import L2MModule

    return L2MModule(data_state)


def length_batches(
    lengths: np.ndarray, batch: int, bucketed: bool, count: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """``count`` batches of row indices into ``lengths`` [N, 2] (motion steps, words): shuffled, or
    cut from the length-sorted order (``bucketed``); each batch is drawn at random from all."""
    order = rng.permutation(len(lengths))
    if bucketed:
        order = order[np.argsort(lengths[order, 0], kind="stable")]
    batches = [order[i : i + batch] for i in range(0, len(order) - batch + 1, batch)]
    return [batches[i] for i in rng.choice(len(batches), size=min(count, len(batches)), replace=False)]


def _batch(lengths: np.ndarray, vocab_size: int, g: torch.Generator):  # noqa: ANN202
    from m2l_l2m.data.datasets import MotionLanguageBatch

    steps, words = torch.as_tensor(lengths[:, 0]), torch.as_tensor(lengths[:, 1] + 2)  # + SOS, EOS
    b, t, L = len(lengths), int(steps.max()), int(words.max())
    active = (torch.arange(t)[None] < steps[:, None]).float()
    motion = torch.cat([torch.randn(b, t, len(KITML_JOINTS), generator=g) * active[..., None], active[..., None]], -1)
    ids = torch.randint(len(SPECIAL_TOKENS), vocab_size, (b, L), generator=g)
    ids = ids.masked_fill(torch.arange(L)[None] >= words[:, None], PAD_ID)
    ids[:, 0] = SOS_ID
    ids[torch.arange(b), words - 1] = EOS_ID
    return MotionLanguageBatch(motion, steps, ids, words, [str(i) for i in range(b)], [[""]] * b, [""] * b)


def bench_train(
    task: str = "l2m",
    batch: int = 64,
    batches: int = 4,
    vocab_size: int = 1344,
    compile_cells: bool = False,
    threads: int | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Samples/s of full training steps, per batching scheme, with FLOPs and the projected epoch times.

    Each batch runs once under the FLOP counter (which also warms up), then once timed; with
    ``compile_cells`` the same batches run again with the compiled LN-GRU step (``compiled``,
    ``compile_speedup``). The weights change with every step, as in training.
    """
    if task not in ("m2l", "l2m"):
        raise ValueError(f"task must be m2l or l2m, got {task!r}")
    if threads:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    rng, g = np.random.default_rng(seed), torch.Generator().manual_seed(seed)
    all_lengths = np.array([(frames // 10, words) for frames, words in preset_lengths("kit", seed)])
    all_lengths = all_lengths[all_lengths[:, 0] <= MAX_STEPS]
    if compile_cells and task != "l2m":
        raise ValueError("--compile is for l2m: motion to language uses torch's own GRU")
    module = _module(task, vocab_size).train()
    train_step = _train_step(module, task)
    peak = matmul_peak_gflops()
    out: dict[str, Any] = {"task": task, "batch": batch, "threads": torch.get_num_threads(),
                           "compile": compile_cells, "peak_gflops": round(peak, 1)}  # fmt: skip
    schemes = {scheme: [_batch(all_lengths[rows], vocab_size, g)
                        for rows in length_batches(all_lengths, batch, scheme == "bucketed", batches, rng)]
               for scheme in ("random", "bucketed")}  # fmt: skip
    # one untimed pass over each scheme's batches: their FLOPs and their products timed alone
    measured = {scheme: ceiling(lambda bs=bs: [train_step(b) for b in bs], sum(len(b) for b in bs), peak)
                for scheme, bs in schemes.items()}  # fmt: skip
    flops = {scheme: f for scheme, (f, _) in measured.items()}
    limits = {scheme: keys for scheme, (_, keys) in measured.items()}
    for compiled in (False, True) if compile_cells else (False,):
        set_compiled(module, compiled)
        if compiled:  # compile before anything is timed: the first calls of each shape pay for it
            started = time.perf_counter()
            for b in (schemes["random"][0], schemes["bucketed"][0]):
                train_step(b)
            out["compile_s"] = round(time.perf_counter() - started, 1)
        result = {scheme: _timed_scheme(train_step, bs, flops[scheme], limits[scheme], peak)
                  for scheme, bs in schemes.items()}  # fmt: skip
        if compiled:
            out["compiled"] = result
            out["compile_speedup"] = {s: round(result[s]["samples_per_s"] / out[s]["samples_per_s"], 2)
                                      for s in schemes}  # fmt: skip
        else:
            out.update(result)
    out["kitml_epoch_samples"] = KITML_TRAIN_SAMPLES
    return out


def _train_step(module, task: str) -> Callable[[Any], None]:  # noqa: ANN001
    """One optimiser step of ``module`` on a batch: its training loss, backward, step."""
    optimizer = module.configure_optimizers()

    def train_step(b) -> None:  # noqa: ANN001
        optimizer.zero_grad(set_to_none=True)
        if task == "m2l":
            loss = module._loss(b)
        else:
            joint, flag, duration = module._losses(b)
            loss = joint + flag + (duration if duration is not None else 0.0)
        loss.backward()
        optimizer.step()

    return train_step


def _timed_scheme(train_step: Callable[[Any], None], batches: list, flops: int, limits: dict[str, Any],
                  peak: float) -> dict[str, Any]:  # fmt: skip
    """One timed pass of ``train_step`` over a scheme's batches: samples/s, padding, the projected
    KIT-ML epoch and the paper's 100 epochs, FLOPs against the peak."""
    started = time.perf_counter()
    for b in batches:
        train_step(b)
    seconds = time.perf_counter() - started
    samples = sum(len(b) for b in batches)
    padded = sum(len(b) * int(b.motion.shape[1]) for b in batches)
    real = sum(int(b.motion_lengths.sum()) for b in batches)
    epoch_s = KITML_TRAIN_SAMPLES / (samples / seconds)
    return {
        "samples_per_s": round(samples / seconds, 1),
        "padding_fraction": round(1 - real / padded, 3),
        "kitml_epoch_s": round(epoch_s, 1),
        "paper_100_epochs_h": round(epoch_s * PAPER_EPOCHS / 3600, 1),
        **efficiency(flops, seconds, peak),
        **limits,
        "flops_per_sample": int(flops / samples),
    }


def print_train_bench(result: dict[str, Any]) -> None:
    print(f"training steps of the paper-size {result['task']} model (batch {result['batch']}, {result['threads']} "
          f"threads, compile {result['compile']}; matmul peak {result['peak_gflops']} GFLOP/s)")  # fmt: skip
    if "compile_s" in result:
        print(f"  first step with compilation: {result['compile_s']} s")
    rows = [("eager", result)] + ([("compiled", result["compiled"])] if "compiled" in result else [])
    for variant, figures in rows:
        for scheme in ("random", "bucketed"):
            r = figures[scheme]
            print(f"  {variant:8s} {scheme:8s}: {r['samples_per_s']:.1f} samples/s, padding "
                  f"{r['padding_fraction']:.0%}, {r['achieved_gflops']:.1f} GFLOP/s ({r['peak_fraction']:.0%} "
                  f"of peak); KIT-ML epoch "
                  f"({result['kitml_epoch_samples']:,} samples) {r['kitml_epoch_s']:.0f} s, "
                  f"100 epochs {r['paper_100_epochs_h']:.1f} h; its products alone "
                  f"{r['products_gflops']:.1f} GFLOP/s ({r['products_peak_fraction']:.0%}), at most "
                  f"{r['ceiling_items_per_s']:.1f} samples/s")  # fmt: skip
    if "compile_speedup" in result:
        print(f"  compiled / eager: {result['compile_speedup']}")
