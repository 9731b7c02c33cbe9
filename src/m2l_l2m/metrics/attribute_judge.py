"""An independent judge of a step's side and direction: per kind and attribute a random forest over
the hand features of :func:`~m2l_l2m.metrics.kind_judge.kind_features`, fit on recorded motions
(or recorded steps) of that kind with their true side or direction.

It shares nothing with the models it scores (no describer reads the piece), so that its reading of
the recordings' own pieces is the ceiling of a generator's per-step figures on every training seed
alike, where a describer's round trip is as good as that seed's describer.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
import torch
from sklearn.ensemble import RandomForestClassifier

from m2l_l2m.metrics.kind_judge import kind_features

JUDGED_ATTRIBUTES = ("side", "direction")


class AttributeJudge:
    """Per (kind, attribute) with at least two values among the fitted motions, a random forest
    that names the value (``"left"``, ``"backward"``, ...) of a motion known to be of that kind."""

    def __init__(self, trees: int = 200, seed: int = 0) -> None:
        self.trees, self.seed = trees, seed
        self.forests: dict[tuple[str, str], RandomForestClassifier] = {}
        self.constant: dict[tuple[str, str], str] = {}

    def fit(self, motions: Sequence[torch.Tensor | np.ndarray], kinds: Sequence[str],
            attributes: Sequence[dict[str, str | None]]) -> AttributeJudge:  # fmt: skip
        """``motions`` [T_i, J] with their ``kinds`` and their ``attributes`` (per motion a dict
        holding ``side`` and ``direction``, None where the kind has none).

        :raises ValueError: where the three differ in length or are empty.
        """
        if not (len(motions) == len(kinds) == len(attributes)) or not motions:
            raise ValueError(
                f"need as many kinds and attributes as motions (and some), got {len(motions)}, {len(kinds)} and "
                f"{len(attributes)}"
            )
        groups: dict[tuple[str, str], list[tuple[np.ndarray, str]]] = defaultdict(list)
        for motion, kind, values in zip(motions, kinds, attributes):
            for attribute in JUDGED_ATTRIBUTES:
                if values.get(attribute) is not None:
                    groups[(str(kind), attribute)].append((kind_features(motion), str(values[attribute])))
        for key, rows in groups.items():
            labels = [label for _, label in rows]
            if len(set(labels)) < 2:
                self.constant[key] = labels[0]
                continue
            forest = RandomForestClassifier(n_estimators=self.trees, random_state=self.seed, n_jobs=1)
            self.forests[key] = forest.fit(np.stack([features for features, _ in rows]), labels)
        return self

    def judges(self, kind: str, attribute: str) -> bool:
        """Whether the judge has seen motions of ``kind`` with ``attribute``."""
        return (kind, attribute) in self.forests or (kind, attribute) in self.constant

    def predict(self, motion: torch.Tensor | np.ndarray, kind: str, attribute: str) -> str | None:
        """The ``attribute`` of ``motion`` [T, J], read as a motion of ``kind``; None where the judge
        never saw that kind with that attribute."""
        key = (str(kind), attribute)
        if key in self.constant:
            return self.constant[key]
        if key not in self.forests:
            return None
        return str(self.forests[key].predict(kind_features(motion)[None])[0])
