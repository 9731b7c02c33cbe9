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
from torch.utils._python_dispatch import TorchDispatchMode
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


_PRODUCTS = (torch.ops.aten.mm.default, torch.ops.aten.addmm.default, torch.ops.aten.bmm.default,
             torch.ops.aten.baddbmm.default)  # fmt: skip


class _ProductRecorder(TorchDispatchMode):
    """Records each matrix product dispatched: the op and its arguments' shapes, strides and dtypes."""

    def __init__(self) -> None:
        super().__init__()
        self.calls: list[tuple[Any, tuple, dict]] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):  # noqa: ANN001, ANN204
        kwargs = kwargs or {}
        if func in _PRODUCTS:
            spec = lambda a: (a.shape, a.stride(), a.dtype) if isinstance(a, torch.Tensor) else a  # noqa: E731
            self.calls.append((func, tuple(spec(a) for a in args), dict(kwargs)))
        return func(*args, **kwargs)


def _operand(spec: tuple, cache: dict) -> torch.Tensor:
    """A random tensor with the recorded shape, strides and dtype (one per distinct spec)."""
    if spec not in cache:
        shape, stride, dtype = spec
        storage = 1 + sum((n - 1) * s for n, s in zip(shape, stride) if n > 0)
        cache[spec] = torch.randn(storage, dtype=dtype).as_strided(shape, stride)
    return cache[spec]


def products_ceiling(fn: Callable[[], Any], repeats: int = 3) -> dict[str, float | int]:
    """How fast the matrix products of ``fn`` alone run on this machine: the ceiling of any
    implementation that does the same products, however little else it does.

    ``fn`` runs once while its products (``mm``, ``addmm``, ``bmm``, ``baddbmm``, those inside
    ``nn.GRU`` and the backward's included) are recorded; then the same products, in the same order,
    with the same shapes, strides and dtypes, on random operands, are timed alone (best of
    ``repeats``, torch's current thread count).

    :return: ``products`` (how many), ``products_flops``, ``products_s`` (seconds of them alone).
    """
    recorder = _ProductRecorder()
    with recorder:
        fn()
    cache: dict = {}
    calls = [
        (func, tuple(_operand(a, cache) if isinstance(a, tuple) and len(a) == 3 and isinstance(a[2], torch.dtype)
                     else a for a in args), kwargs)
        for func, args, kwargs in recorder.calls
    ]  # fmt: skip
    flops = 0
    for _, args, _ in calls:
        tensors = [a for a in args if isinstance(a, torch.Tensor)]
        first, second = tensors[-2], tensors[-1]  # (bias,) a, b
        flops += 2 * math.prod(first.shape) * second.shape[-1]
    best = float("inf")
    with torch.no_grad():
        for _ in range(max(1, repeats) + 1):  # the first run warms up
            started = time.perf_counter()
            for func, args, kwargs in calls:
                func(*args, **kwargs)
            best = min(best, time.perf_counter() - started)
    return {"products": len(calls), "products_flops": int(flops), "products_s": best}


def ceiling(fn: Callable[[], Any], items: float, peak_gflops: float) -> dict[str, float | int]:
    """The benchmark JSON's ceiling keys for ``fn``, which makes ``items`` items: its products alone
    (:func:`products_ceiling`) as ``products``, ``products_flops``, ``products_s``, ``products_gflops`` and
    ``products_peak_fraction``, and ``ceiling_items_per_s``: items per second if nothing but the
    products took time. A target above the ceiling cannot be reached by leaner code around the same
    products, only by fewer or larger ones."""
    measured = products_ceiling(fn)
    seconds = measured["products_s"]
    gflops = measured["products_flops"] / seconds / 1e9
    return {
        "products": measured["products"],
        "products_flops": measured["products_flops"],
        "products_s": round(seconds, 6),
        "products_gflops": round(gflops, 1),
        "products_peak_fraction": round(gflops / peak_gflops, 3),
        "ceiling_items_per_s": round(items / seconds, 1),
    }
