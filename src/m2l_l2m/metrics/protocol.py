"""The text-to-motion protocol of Guo et al. (CVPR 2022; their repository's ``eval`` code) on
embeddings of a text-motion evaluator: R-precision top 1/2/3 in shuffled batches of 32, MM-Dist,
FID, Diversity and MultiModality, each repeated and reported as mean and 95 % interval.

Definitions as there: distances are Euclidean; R-precision ranks, for each text of a batch of 32,
the batch's 32 motions by distance and counts the text's own motion within the first k (a last
batch under 32 is dropped); MM-Dist is the mean distance of matched text and motion; FID is the
Fréchet distance of Gaussians fitted to two sets of motion embeddings; Diversity the mean distance
of 300 random pairs of motions; MultiModality the mean distance of 10 random pairs among the
generations of one sentence. The interval is 1.96 standard deviations of the repeats over sqrt(n).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from m2l_l2m.errors import UsageError

BATCH = 32
DIVERSITY_PAIRS = 300
MULTIMODALITY_PAIRS = 10


@dataclass(frozen=True)
class Estimate:
    """A repeated measure: mean and the half-width of its 95 % interval."""

    mean: float
    interval: float

    def as_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "interval": self.interval}

    def __str__(self) -> str:
        return f"{self.mean:.3f} ± {self.interval:.3f}"


def repeated(measure: Callable[[np.random.Generator], float], times: int, seed: int = 0) -> Estimate:
    """``measure`` repeated ``times`` times with its own random generator each: mean and 95 % interval."""
    if times < 1:
        raise UsageError(f"the protocol repeats each measure at least once, got {times}")
    values = np.array([measure(np.random.default_rng([seed, k])) for k in range(times)], dtype=np.float64)
    spread = 1.96 * values.std() / math.sqrt(times) if times > 1 else 0.0
    return Estimate(float(values.mean()), float(spread))


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances [N, M] between rows of [N, E] and [M, E]."""
    squared = (a * a).sum(1)[:, None] - 2 * a @ b.T + (b * b).sum(1)[None, :]
    return np.sqrt(np.maximum(squared, 0.0))


def r_precision(text: np.ndarray, motion: np.ndarray, rng: np.random.Generator, top: int = 3) -> np.ndarray:
    """Top-1..``top`` retrieval accuracy [top] of matched rows, in shuffled batches of :data:`BATCH`.

    :raises ValueError: for fewer than :data:`BATCH` pairs, or unmatched shapes.
    """
    if text.shape != motion.shape:
        raise UsageError(f"text embeddings {text.shape} and motion embeddings {motion.shape} must match")
    if len(text) < BATCH:
        raise UsageError(f"R-precision ranks within batches of {BATCH}: got only {len(text)} pairs")
    order = rng.permutation(len(text))
    hits, batches = np.zeros(top), len(text) // BATCH
    for b in range(batches):
        rows = order[b * BATCH : (b + 1) * BATCH]
        ranks = np.argsort(_distances(text[rows], motion[rows]), axis=1)
        position = np.argmax(ranks == np.arange(BATCH)[:, None], axis=1)  # where each text's own motion lies
        hits += [(position < k).mean() for k in range(1, top + 1)]
    return hits / batches


def mm_dist(text: np.ndarray, motion: np.ndarray) -> float:
    """Mean distance between each text and its motion."""
    return float(np.linalg.norm(text - motion, axis=1).mean())


def fid(a: np.ndarray, b: np.ndarray) -> float:
    """Fréchet distance between Gaussians fitted to the rows of ``a`` and ``b`` ([N, E], [M, E])."""
    mu_a, mu_b = a.mean(0), b.mean(0)
    cov_a, cov_b = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    root = linalg.sqrtm(cov_a @ cov_b)
    if not np.isfinite(root).all():  # a singular product: nudge both, as Guo et al.'s code does
        offset = np.eye(len(cov_a)) * 1e-6
        root = linalg.sqrtm((cov_a + offset) @ (cov_b + offset))
    root = root.real
    return float(((mu_a - mu_b) ** 2).sum() + np.trace(cov_a) + np.trace(cov_b) - 2 * np.trace(root))


def diversity(motion: np.ndarray, rng: np.random.Generator, pairs: int = DIVERSITY_PAIRS) -> float:
    """Mean distance of ``pairs`` random pairs of rows (Guo et al.: 300 on KIT-ML).

    :raises ValueError: when there are fewer rows than pairs.
    """
    if len(motion) < pairs:
        raise UsageError(f"Diversity draws {pairs} pairs: got only {len(motion)} motions")
    first, second = rng.choice(len(motion), pairs, replace=False), rng.choice(len(motion), pairs, replace=False)
    return float(np.linalg.norm(motion[first] - motion[second], axis=1).mean())


def multimodality(groups: np.ndarray, rng: np.random.Generator, pairs: int = MULTIMODALITY_PAIRS) -> float:
    """Mean distance of ``pairs`` random pairs among each sentence's generations: [S, G, E] -> float.

    :raises ValueError: when a sentence has fewer than ``pairs`` generations.
    """
    if groups.shape[1] < pairs:
        raise UsageError(f"MultiModality draws {pairs} pairs per sentence: got {groups.shape[1]} generations")
    first = np.stack([rng.choice(groups.shape[1], pairs, replace=False) for _ in range(len(groups))])
    second = np.stack([rng.choice(groups.shape[1], pairs, replace=False) for _ in range(len(groups))])
    rows = np.arange(len(groups))[:, None]
    return float(np.linalg.norm(groups[rows, first] - groups[rows, second], axis=-1).mean())


def protocol_row(
    text: np.ndarray,
    motion: np.ndarray,
    real_motion: np.ndarray,
    groups: np.ndarray | None = None,
    times: int = 20,
    seed: int = 0,
) -> dict[str, dict[str, float]]:
    """The papers' row for motions ``motion`` [N, E] of texts ``text`` [N, E]: R-precision top 1/2/3,
    FID against ``real_motion``, MM-Dist, Diversity and (with ``groups`` [S, G, E]) MultiModality,
    each as mean and 95 % interval over ``times`` repeats."""
    precision = [repeated(lambda rng, k=k: float(r_precision(text, motion, rng)[k]), times, seed) for k in range(3)]
    row = {f"top{k + 1}": precision[k].as_dict() for k in range(3)}
    row["fid"] = Estimate(fid(real_motion, motion), 0.0).as_dict()
    row["mm_dist"] = Estimate(mm_dist(text, motion), 0.0).as_dict()
    pairs = min(DIVERSITY_PAIRS, len(motion))
    row["diversity"] = repeated(lambda rng: diversity(motion, rng, pairs), times, seed).as_dict()
    if groups is not None:
        row["multimodality"] = repeated(lambda rng: multimodality(groups, rng), times, seed).as_dict()
    return row
