"""Corpus BLEU-4 of the rank-k hypothesis against all references, k = 1..W (the paper's table 2)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import nn
from torchmetrics.text import BLEUScore


class RankedBleu(nn.Module):
    """W corpus-BLEU accumulators, one per hypothesis rank.

    ``update`` adds n-gram statistics (summed over batches and, under DDP, over ranks: torchmetrics
    states reduce with ``sum``), so ``compute`` is true corpus BLEU, not a mean of sentence scores.
    """

    def __init__(self, ranks: int = 5, n_gram: int = 4, smooth: bool = False) -> None:
        super().__init__()
        self.ranks = ranks
        self.metrics = nn.ModuleList(BLEUScore(n_gram=n_gram, smooth=smooth) for _ in range(ranks))
        self.updated = False

    def update(self, hypotheses: Sequence[Sequence[str]], references: Sequence[Sequence[str]]) -> None:
        """:param hypotheses: per item, its W ranked hypotheses (normalised strings).
        :param references: per item, all of its reference strings."""
        if len(hypotheses) != len(references):
            raise ValueError(f"{len(hypotheses)} hypothesis lists for {len(references)} reference lists")
        refs = [list(r) for r in references]
        for k, metric in enumerate(self.metrics):
            metric.update([h[k] for h in hypotheses], refs)
        self.updated = True

    def compute(self) -> list[float]:
        return [float(m.compute()) for m in self.metrics]

    def reset(self) -> None:
        for m in self.metrics:
            m.reset()
        self.updated = False


def corpus_bleu(hypotheses: Sequence[str], references: Sequence[Sequence[str]], n_gram: int = 4) -> float:
    """Corpus BLEU of one hypothesis per item against all its references."""
    metric = BLEUScore(n_gram=n_gram)
    metric.update(list(hypotheses), [list(r) for r in references])
    return float(metric.compute()) if hypotheses else 0.0
