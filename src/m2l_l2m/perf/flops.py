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
from dataclasses import dataclass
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


@dataclass(frozen=True)
class _Operand:
    """A recorded product's tensor argument: enough to make a random one like it."""

    shape: tuple[int, ...]
    stride: tuple[int, ...]
    dtype: torch.dtype

    def make(self) -> torch.Tensor:
        storage = 1 + sum((n - 1) * s for n, s in zip(self.shape, self.stride) if n > 0)
        return torch.randn(storage, dtype=self.dtype).as_strided(self.shape, self.stride)


class _ProductRecorder(TorchDispatchMode):
    """Records each matrix product dispatched (the op, its operands as :class:`_Operand`, the other
    arguments) and its FLOPs, 2 m n k (batched: times the batch)."""

    def __init__(self) -> None:
        super().__init__()
        self.calls: list[tuple[Any, tuple, dict]] = []
        self.flops = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):  # noqa: ANN001, ANN204
        kwargs = kwargs or {}
        if func in _PRODUCTS:
            a, b = args[-2], args[-1]  # (bias,) a, b
            self.flops += 2 * math.prod(a.shape) * b.shape[-1]
            spec = lambda x: _Operand(tuple(x.shape), x.stride(), x.dtype) if isinstance(x, torch.Tensor) else x  # noqa: E731
            self.calls.append((func, tuple(spec(x) for x in args), dict(kwargs)))
        return func(*args, **kwargs)


def products_ceiling(fn: Callable[[], Any], repeats: int = 3) -> dict[str, float | int]:
    """How fast the matrix products of ``fn`` alone run on this machine: the ceiling of any
    implementation that does the same products, however little else it does.

    ``fn`` runs once while its products (``mm``, ``addmm``, ``bmm``, ``baddbmm``, those inside
    ``nn.GRU`` and the backward's included) are recorded, and its FLOPs are counted as
    :func:`count_flops` counts them (the same run); then the same products, in the same order, with
    the same shapes, strides and dtypes, on random operands, are timed alone (best of ``repeats``,
    torch's current thread count).

    :return: ``flops`` (all counted, layer norms included), ``products`` (how many),
        ``products_flops``, ``products_s`` (seconds of them alone).
    """
    recorder = _ProductRecorder()
    with recorder:
        _, flops = count_flops(fn)
    made: dict[_Operand, torch.Tensor] = {}
    operand = lambda x: made.setdefault(x, x.make()) if isinstance(x, _Operand) else x  # noqa: E731
    calls = [(func, tuple(operand(x) for x in args), kwargs) for func, args, kwargs in recorder.calls]
    best = float("inf")
    with torch.no_grad():
        for _ in range(max(1, repeats) + 1):  # the first run warms up
            started = time.perf_counter()
            for func, args, kwargs in calls:
                func(*args, **kwargs)
            best = min(best, time.perf_counter() - started)
    return {"flops": flops, "products": len(calls), "products_flops": recorder.flops, "products_s": best}


def ceiling(fn: Callable[[], Any], items: float, peak_gflops: float) -> tuple[int, dict[str, float | int]]:
    """Run ``fn`` (which makes ``items`` items) once to count its FLOPs and time its products alone
    (:func:`products_ceiling`): (the FLOPs, as :func:`count_flops` gives them; the benchmark JSON's
    ceiling keys ``products``, ``products_flops``, ``products_s``, ``products_gflops``,
    ``products_peak_fraction`` and ``ceiling_items_per_s``, items per second if nothing but the
    products took time). A target above the ceiling cannot be reached by leaner code around the
    same products, only by fewer or larger ones."""
    measured = products_ceiling(fn)
    seconds = measured["products_s"]
    gflops = measured["products_flops"] / seconds / 1e9
    return measured["flops"], {
        "products": measured["products"],
        "products_flops": measured["products_flops"],
        "products_s": round(seconds, 6),
        "products_gflops": round(gflops, 1),
        "products_peak_fraction": round(gflops / peak_gflops, 3),
        "ceiling_items_per_s": round(items / seconds, 1),
    }
