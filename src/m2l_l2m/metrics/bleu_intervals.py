"""How far a corpus BLEU can be trusted: bootstrap intervals over items, paired ratios, and the
agreement of the references with each other (the level a describer that writes like the
annotators reaches).

Corpus BLEU is a function of n-gram counts summed over items, so each item's counts are taken once
(torchmetrics' own ``BLEUScore`` states) and a bootstrap resample is a weighted sum of them: a
thousand resamples cost one matrix product, and every resample is exactly the corpus BLEU of the
resampled items (tested against torchmetrics).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from torchmetrics.text import BLEUScore


def bleu_statistics(hypotheses: Sequence[str], references: Sequence[Sequence[str]], n_gram: int = 4) -> np.ndarray:
    """Per item, the counts corpus BLEU sums.

    :returns: ``(N, 2 * n_gram + 2)`` float64: clipped n-gram matches (``n_gram`` columns), n-gram
        counts of the hypothesis (``n_gram``), hypothesis length, closest reference length.
    """
    if len(hypotheses) != len(references):
        raise ValueError(f"{len(hypotheses)} hypotheses for {len(references)} reference lists")
    metric = BLEUScore(n_gram=n_gram)
    rows = np.zeros((len(hypotheses), 2 * n_gram + 2))
    for i, (hypothesis, refs) in enumerate(zip(hypotheses, references)):
        if not refs:
            raise ValueError(f"item {i} has no references")
        metric.reset()
        metric.update([hypothesis], [list(refs)])
        rows[i, :n_gram] = metric.numerator.numpy()
        rows[i, n_gram : 2 * n_gram] = metric.denominator.numpy()
        rows[i, -2] = float(metric.preds_len)
        rows[i, -1] = float(metric.target_len)
    return rows


def bleu_from_statistics(totals: np.ndarray, n_gram: int = 4) -> np.ndarray:
    """Corpus BLEU (uniform weights, no smoothing: torchmetrics' formula) of summed statistics.

    :param totals: ``(..., 2 * n_gram + 2)``, sums of :func:`bleu_statistics` rows.
    :returns: ``(...)`` BLEU values; 0 where some n-gram order has no match.
    """
    numerator, denominator = totals[..., :n_gram], totals[..., n_gram : 2 * n_gram]
    preds_len, target_len = totals[..., -2], totals[..., -1]
    matched = numerator.min(axis=-1) > 0
    # clamped so that rows without a match stay finite; they are set to 0 below
    log_precision = np.log(np.maximum(numerator, 1e-300) / np.maximum(denominator, 1.0))
    brevity = np.exp(np.minimum(0.0, 1 - target_len / np.maximum(preds_len, 1e-300)))
    return np.where(matched, brevity * np.exp(log_precision.mean(axis=-1)), 0.0)


def resample_weights(items: int, resamples: int, seed: int) -> np.ndarray:
    """``(resamples, items)`` multiplicities of a bootstrap over items (each row sums to ``items``)."""
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, items, size=(resamples, items))
    flat = (draws + items * np.arange(resamples)[:, None]).ravel()
    return np.bincount(flat, minlength=resamples * items).reshape(resamples, items).astype(np.float64)


@dataclass(frozen=True)
class Interval:
    """A point estimate and its percentile bootstrap interval."""

    value: float
    low: float
    high: float

    def as_dict(self) -> dict[str, float]:
        return {"value": self.value, "low": self.low, "high": self.high}


def _interval(value: float, samples: np.ndarray, level: float) -> Interval:
    tail = (1 - level) / 2 * 100
    low, high = np.percentile(samples, [tail, 100 - tail])
    return Interval(float(value), float(low), float(high))


def check_bootstrap(level: float, resamples: int) -> None:
    """Refuse a level outside (0, 1) or a resample count below 1 (before any work is done)."""
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    if resamples < 1:
        raise ValueError(f"resamples must be positive, got {resamples}")


def bleu_interval(
    hypotheses: Sequence[str],
    references: Sequence[Sequence[str]],
    resamples: int = 1000,
    level: float = 0.95,
    seed: int = 0,
) -> Interval:
    """Corpus BLEU-4 with its percentile bootstrap interval over items."""
    check_bootstrap(level, resamples)
    stats = bleu_statistics(hypotheses, references)
    value = float(bleu_from_statistics(stats.sum(axis=0)))
    samples = bleu_from_statistics(resample_weights(len(stats), resamples, seed) @ stats)
    return _interval(value, samples, level)


def paired_ratio_interval(
    hypotheses: Sequence[str],
    baseline: Sequence[str],
    references: Sequence[Sequence[str]],
    resamples: int = 1000,
    level: float = 0.95,
    seed: int = 0,
) -> Interval:
    """BLEU(hypotheses) / BLEU(baseline) on the same items, with a paired bootstrap interval (each
    resample draws the same items for both, so what the items share cancels)."""
    check_bootstrap(level, resamples)
    ours, theirs = bleu_statistics(hypotheses, references), bleu_statistics(baseline, references)
    denominator = float(bleu_from_statistics(theirs.sum(axis=0)))
    if denominator == 0:
        raise ValueError("the baseline's BLEU is 0: no ratio")
    weights = resample_weights(len(ours), resamples, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        samples = bleu_from_statistics(weights @ ours) / bleu_from_statistics(weights @ theirs)
    value = float(bleu_from_statistics(ours.sum(axis=0))) / denominator
    return _interval(value, samples[np.isfinite(samples)], level)


def held_out_references(
    references: Sequence[Sequence[str]], hypotheses: Sequence[str] | None = None
) -> tuple[list[str], list[list[str]]]:
    """Rows for the reference agreement: for every item with at least two references and every
    reference j of it, (reference j, the item's other references); with ``hypotheses``, the item's
    hypothesis instead of reference j, against the same other references."""
    held, rest = [], []
    for i, refs in enumerate(references):
        if len(refs) < 2:
            continue
        for j, ref in enumerate(refs):
            held.append(ref if hypotheses is None else hypotheses[i])
            rest.append([r for k, r in enumerate(refs) if k != j])
    return held, rest


def reference_agreement(references: Sequence[Sequence[str]], hypotheses: Sequence[str]) -> dict[str, float | int]:
    """How well the references describe each other, and the hypotheses on the same footing.

    Each reference of an item with two or more is scored against the item's others
    (``references``: the annotators' BLEU, the level that describing like an annotator reaches);
    ``hypotheses`` is the describer's BLEU against exactly the same reference sets.
    """
    held, rest = held_out_references(references)
    if not held:
        return {"rows": 0, "references": 0.0, "hypotheses": 0.0}
    mine, _ = held_out_references(references, hypotheses)
    human = float(bleu_from_statistics(bleu_statistics(held, rest).sum(axis=0)))
    model = float(bleu_from_statistics(bleu_statistics(mine, rest).sum(axis=0)))
    return {"rows": len(held), "references": human, "hypotheses": model}
