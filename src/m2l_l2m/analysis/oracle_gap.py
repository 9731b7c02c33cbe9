"""How much a side or a direction word could tell about a motion: the oracle gap (``m2l analyze oracle-gap``).

The mirror swap of ``m2l analyze generation`` measures how much a trained decoder's likelihood of
a recorded motion drops when its sentence's "left"/"right" or "forward"/"backward" are swapped.
This module measures what there is to gain, from the recorded motions alone, in the same units
(nats per frame), for a simple model that knows the kind, the word and how far through the motion
a frame is (as the decoder's progress input tells it):

- the motions of a kind are grouped by their true side or direction (the synthetic corpus's
  truths) and cut into ``bins`` bins of progress t / T;
- per bin and feature: each group's mean frame, and the frames' variance within the group
  (pooled over the pair's two groups, floored at ``variance_floor``);
- the gap of a pair (a, b) is the expected log-likelihood ratio per frame, under diagonal
  Gaussians with these means and the pooled variance, of a frame of a under a's mean against
  b's: sum_f (mu_a - mu_b)^2 / (2 sigma^2), averaged over the bins. The squared difference is
  corrected for the noise of the means (minus s_a^2 / n_a + s_b^2 / n_b, s^2 the variance of the
  motions' own bin means, n the motions): with few motions a gap is not inflated by chance.

A large oracle gap and a small mirror swap: the decoder leaves information unused. Both small: the
word says little about the motion in these features.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from m2l_l2m.errors import UsageError

PAIRS = (("left", "right"), ("forward", "backward"))
ATTRIBUTES = ("side", "direction")


def progress_bins(motion: np.ndarray, bins: int) -> list[np.ndarray]:
    """The frames [T, F] of a motion split into ``bins`` runs of progress t / T (a frame each at least)."""
    if bins < 1:
        raise ValueError(f"bins must be at least 1, got {bins}")
    steps = motion.shape[0]
    if steps == 0:
        raise ValueError("a motion without frames has no progress bins")
    edges = np.linspace(0, steps, bins + 1)
    out = []
    for b in range(bins):
        lo = min(int(np.floor(edges[b])), steps - 1)
        hi = max(lo + 1, int(np.ceil(edges[b + 1])))
        out.append(motion[lo : min(hi, steps)])
    return out


def pair_gap(
    group_a: Sequence[np.ndarray], group_b: Sequence[np.ndarray], bins: int = 10, variance_floor: float = 1e-2
) -> dict[str, Any]:
    """The oracle gap of two groups of motions ([T_i, F] each), nats per frame (module docstring).

    :return: ``gap``, ``per_bin`` [bins] and
        ``per_feature`` [F] (each feature's share, summed over bins and averaged), ``motions`` (n_a, n_b).
    :raises ValueError: for a group of fewer than 2 motions (no variance of the means).
    """
    if len(group_a) < 2 or len(group_b) < 2:
        raise UsageError(f"each group needs at least 2 motions, got {len(group_a)} and {len(group_b)}")
    binned = [[progress_bins(m, bins) for m in group] for group in (group_a, group_b)]
    per_bin, per_feature = [], 0.0
    for b in range(bins):
        means, noise, frames, variance_sum = [], [], 0, 0.0
        for group in binned:
            own = np.stack([motion[b].mean(0) for motion in group])  # [n, F]: each motion's mean frame
            stacked = np.concatenate([motion[b] for motion in group])  # [frames, F]
            means.append(stacked.mean(0))
            noise.append(own.var(0, ddof=1) / len(group))
            variance_sum = variance_sum + ((stacked - stacked.mean(0)) ** 2).sum(0)
            frames += stacked.shape[0]
        variance = np.maximum(variance_sum / max(frames - 2, 1), variance_floor)
        separation = (means[0] - means[1]) ** 2 - noise[0] - noise[1]
        contribution = separation / (2 * variance)
        per_bin.append(float(contribution.sum()))
        per_feature = per_feature + contribution / bins
    return {
        "gap": float(np.mean(per_bin)),
        "per_bin": per_bin,
        "per_feature": np.asarray(per_feature).tolist(),
        "motions": (len(group_a), len(group_b)),
    }


def oracle_gaps(
    motions: Sequence[np.ndarray], truths: Sequence[dict[str, Any]], feature_names: Sequence[str],
    bins: int = 10, min_motions: int = 3, variance_floor: float = 1e-2, top: int = 3,
) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Per kind and pair of words: the oracle gap, the motions per word and the ``top`` features
    that carry it. Kinds whose two words have fewer than ``min_motions`` motions each are left out.

    :param motions: [T_i, F] features as the model sees them (z-scored, at its rate).
    :param truths: the synthetic corpus's truth of each motion (``kind``, ``side``, ``direction``).
    """
    if len(motions) != len(truths):
        raise ValueError(f"{len(motions)} motions but {len(truths)} truths")
    if min_motions < 2:
        raise UsageError(f"min_motions must be at least 2, got {min_motions}")
    out: dict[str, dict[str, Any]] = {}
    for kind in sorted({t["kind"] for t in truths}):
        for attribute in ATTRIBUTES:
            for a, b in PAIRS:
                groups = [[m for m, t in zip(motions, truths) if t["kind"] == kind and t.get(attribute) == word]
                          for word in (a, b)]  # fmt: skip
                if min(len(g) for g in groups) < min_motions:
                    continue
                result = pair_gap(*groups, bins=bins, variance_floor=variance_floor)
                order = np.argsort(result["per_feature"])[::-1][:top]
                out.setdefault(kind, {})[f"{a}/{b}"] = {
                    "attribute": attribute,
                    "gap": round(result["gap"], 3),
                    "motions": list(result["motions"]),
                    "top_features": [(feature_names[i], round(result["per_feature"][i], 3)) for i in order],
                }
    return out


def oracle_gap_markdown(gaps: dict[str, dict[str, Any]], title: str = "") -> str:
    """The gaps as a table: kind, words, motions per word, gap (nats per frame), the top features."""
    lines = [f"# Oracle gap{': ' + title if title else ''}", "",
             "| kind | words | motions | gap (nats per frame) | carried by |", "|---|---|---|---:|---|"]  # fmt: skip
    for kind, pairs in gaps.items():
        for words, g in pairs.items():
            carried = ", ".join(f"{name} {share:.2f}" for name, share in g["top_features"])
            lines.append(f"| {kind} | {words} | {g['motions'][0]} / {g['motions'][1]} | {g['gap']:.2f} | {carried} |")
    return "\n".join(lines) + "\n"
