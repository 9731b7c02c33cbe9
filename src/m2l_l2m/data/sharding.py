"""Splitting data between distributed ranks.

The DataModule shards its own loaders (the trainer configs set ``use_distributed_sampler: false``),
because Lightning's injected ``DistributedSampler`` pads evaluation data by repeating examples, and
a repeated motion counts twice in corpus BLEU. Training shards are padded to equal length (ranks
must take the same number of optimiser steps); evaluation shards are not (ranks only meet at the
epoch-end reductions, so uneven shards are fine).
"""

from __future__ import annotations

from collections.abc import Iterator

import torch.distributed as dist
from torch.utils.data import Sampler


def world() -> tuple[int, int]:
    """``(rank, world_size)`` of the current process group, ``(0, 1)`` outside torch.distributed."""
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


class EvalShardSampler(Sampler[int]):
    """Indices ``rank, rank + world, ...`` of ``range(n)``: every index on exactly one rank, in order.

    >>> list(EvalShardSampler(5, rank=1, world_size=2))
    [1, 3]
    """

    def __init__(self, n: int, rank: int | None = None, world_size: int | None = None) -> None:
        default_rank, default_world = world()
        self.n = n
        self.rank = default_rank if rank is None else rank
        self.world_size = default_world if world_size is None else world_size

    def __iter__(self) -> Iterator[int]:
        return iter(range(self.rank, self.n, self.world_size))

    def __len__(self) -> int:
        return len(range(self.rank, self.n, self.world_size))
