"""FLOPs of what a benchmark ran, and this machine's float32 matmul peak in the same run.

What is counted: every matrix product torch dispatches (``mm``, ``addmm``, ``bmm`` and the products
inside ``nn.GRU``, 2 m n k each, through :class:`torch.utils.flop_counter.FlopCounterMode`), and
layer norms at 5 FLOPs per element (mean, centring, variance, scaling, affine). Element-wise gate
arithmetic, softmax, top-k and indexing are not counted: they are memory-bound and small beside
the products, so ``peak_fraction`` says how close the products run to the machine's matmul speed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, TypeVar

import torch
from torch.utils.flop_counter import FlopCounterMode

T = TypeVar("T")
LAYER_NORM_FLOPS_PER_ELEMENT = 5


def _layer_norm_flops(input_shape: tuple[int, ...], *args: Any, out_shape: Any = None, **kwargs: Any) -> int:
    return LAYER_NORM_FLOPS_PER_ELEMENT * math.prod(input_shape)


def count_flops(fn: Callable[[], T]) -> tuple[T, int]:
    """Run ``fn`` once under a FLOP counter: (its result, FLOPs counted as the module docstring says).

    The counter slows what it watches, so time a separate run.
    """
    mapping = {torch.ops.aten.native_layer_norm: _layer_norm_flops}
    with FlopCounterMode(display=False, custom_mapping=mapping) as counter:
        result = fn()
    return result, int(counter.get_total_flops())


def matmul_peak_gflops(size: int = 2048, repeats: int = 10) -> float:
    """GFLOP/s of the best of ``repeats`` float32 [size, size] @ [size, size] products on this CPU
    (with torch's current thread count): the speed the benchmarks' products are measured against."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    a @ b  # warm-up
    best = float("inf")
    for _ in range(max(1, repeats)):
        started = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - started)
    return 2 * size**3 / best / 1e9


def efficiency(flops: int, seconds: float, peak_gflops: float) -> dict[str, float | int]:
    """The benchmark JSON's FLOP keys: ``flops`` of one timed run, ``achieved_gflops``,
    ``peak_gflops`` and ``peak_fraction`` (achieved / peak)."""
    achieved = flops / seconds / 1e9
    return {
        "flops": int(flops),
        "achieved_gflops": round(achieved, 2),
        "peak_gflops": round(peak_gflops, 1),
        "peak_fraction": round(achieved / peak_gflops, 3),
    }
