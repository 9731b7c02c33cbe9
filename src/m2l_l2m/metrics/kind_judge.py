"""An independent judge of generated motions: a motion-kind classifier trained on recorded motions.

It shares nothing with the motion-to-language model (scikit-learn on hand features of the joint
curves), so that language to motion is not judged only by the network that the round trip uses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from sklearn.ensemble import RandomForestClassifier


def kind_features(motion: torch.Tensor | np.ndarray) -> np.ndarray:
    """Hand features of one z-scored 10 Hz motion [T, J]: per joint the mean, std, mean |velocity|
    and range over time, [4J]. A motion of one frame has zero velocity."""
    x = np.asarray(motion, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"a motion must be [T, J] with T >= 1, got shape {x.shape}")
    velocity = np.abs(np.diff(x, axis=0)).mean(0) if x.shape[0] > 1 else np.zeros(x.shape[1])
    return np.concatenate([x.mean(0), x.std(0), velocity, x.max(0) - x.min(0)])


class KindJudge:
    """A random forest over :func:`kind_features`: fit on recorded motions and their kinds, then
    name the kind of any motion (generated or recorded)."""

    def __init__(self, trees: int = 200, seed: int = 0) -> None:
        self.forest = RandomForestClassifier(n_estimators=trees, random_state=seed, n_jobs=1)

    def fit(self, motions: Sequence[torch.Tensor | np.ndarray], kinds: Sequence[str]) -> KindJudge:
        if len(motions) != len(kinds) or not motions:
            raise ValueError(f"need as many kinds as motions (and some), got {len(motions)} and {len(kinds)}")
        self.forest.fit(np.stack([kind_features(m) for m in motions]), list(kinds))
        return self

    @property
    def kinds(self) -> list[str]:
        return [str(k) for k in self.forest.classes_]

    def predict(self, motions: Sequence[torch.Tensor | np.ndarray]) -> list[str]:
        if not motions:
            return []
        return [str(k) for k in self.forest.predict(np.stack([kind_features(m) for m in motions]))]


def kind_fidelity(judge: KindJudge, ranked_motions: Sequence[Sequence[torch.Tensor]], kinds: Sequence[str]) -> dict:
    """How often the judge names the input's kind: for the rank-1 motion and for any of the W.

    :param ranked_motions: per input sentence its W generated motions [T_k, J], best first.
    :param kinds: per input the true kind.
    :return: ``{"rank1": float, "any": float, "all": float (all W named right), "n": int,
        "per_kind": {kind: rank-1 share}, "predicted": {kind: count}}``.
    """
    if len(ranked_motions) != len(kinds):
        raise ValueError(f"{len(ranked_motions)} inputs but {len(kinds)} kinds")
    if not kinds:
        return {"rank1": 0.0, "any": 0.0, "n": 0, "per_kind": {}, "predicted": {}}
    flat = [m for motions in ranked_motions for m in motions]
    predicted = iter(judge.predict(flat))
    per_input = [[next(predicted) for _ in motions] for motions in ranked_motions]
    rank1 = [p[0] == k for p, k in zip(per_input, kinds)]
    per_kind = {k: float(np.mean([r for r, kk in zip(rank1, kinds) if kk == k])) for k in sorted(set(kinds))}
    counts: dict[str, int] = {}
    for p in per_input:
        counts[p[0]] = counts.get(p[0], 0) + 1
    return {
        "rank1": float(np.mean(rank1)),
        "any": float(np.mean([k in p for p, k in zip(per_input, kinds)])),
        "all": float(np.mean([all(q == k for q in p) for p, k in zip(per_input, kinds)])),
        "n": len(kinds),
        "per_kind": per_kind,
        "predicted": dict(sorted(counts.items(), key=lambda kv: -kv[1])),
    }


def rank_spread(
    ranked_motions: Sequence[Sequence[np.ndarray]], kinds: Sequence[str],
    recorded: Sequence[np.ndarray], recorded_kinds: Sequence[str],
) -> dict[str, float]:  # fmt: skip
    """How much the W ranked motions of one input differ, in the judge's features (:func:`kind_features`):
    the mean distance between two ranks of one input, and the same between two recorded motions of
    one kind, their ratio (1: the ranks differ as much as two recordings of the kind do; 0: all the
    same motion).

    :return: ``{"ranks": mean distance, "recorded": mean distance, "ratio": ranks / recorded}``.
    """

    def mean_pairwise(group: Sequence[np.ndarray]) -> float | None:
        if len(group) < 2:
            return None
        f = np.stack([kind_features(m) for m in group])
        d = np.linalg.norm(f[:, None] - f[None], axis=-1)
        return float(d[np.triu_indices(len(group), 1)].mean())

    ranks = [v for motions in ranked_motions if (v := mean_pairwise(motions)) is not None]
    by_kind = [mean_pairwise([m for m, k in zip(recorded, recorded_kinds) if k == kind]) for kind in sorted(set(kinds))]
    same_kind = [v for v in by_kind if v is not None]
    a = float(np.mean(ranks)) if ranks else float("nan")
    b = float(np.mean(same_kind)) if same_kind else float("nan")
    return {"ranks": a, "recorded": b, "ratio": a / b if b else float("nan")}
