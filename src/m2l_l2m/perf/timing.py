"""Small timing helpers shared by the benchmarks."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def timed(fn: Callable[[], T], repeats: int = 1) -> tuple[T, float]:
    """(the last result, the median seconds) of ``repeats`` runs of ``fn``."""
    times, result = [], None
    for _ in range(max(1, repeats)):
        started = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - started)
    return result, statistics.median(times)


def ceiling_line(result: dict[str, Any], items: str) -> str:
    """One line on the products alone (:func:`~m2l_l2m.perf.flops.ceiling`'s figures in ``result``)."""
    return (f"its {result['products']} products alone: {result['products_s']:.3f} s, {result['products_gflops']:.1f} "
            f"GFLOP/s ({result['products_peak_fraction']:.0%} of peak), at most {result['ceiling_items_per_s']:.1f} "
            f"{items}/s")  # fmt: skip
