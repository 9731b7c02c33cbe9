"""A reader of motions into their ordered steps, trained on recorded motions: the measure of every
step figure that shares nothing with the models it scores.

Every 10 Hz frame gets the kind of the step it belongs to from a random forest over hand features of
the window around it (per feature the mean, std, mean |velocity| and range over ``window`` frames,
as :func:`~m2l_l2m.metrics.kind_judge.kind_features` of the whole motion); the labels are smoothed
by a majority over ``smooth`` frames, runs shorter than ``min_run`` frames are given to their
neighbours, and the motion reads as its runs in order.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from sklearn.ensemble import RandomForestClassifier


def window_features(motion: np.ndarray, window: int = 11) -> np.ndarray:
    """[T, F] z-scored frames -> [T, 4F]: per frame the mean, std, mean |velocity| and range of each
    feature over the ``window`` frames centred on it (edges repeated)."""
    x = np.asarray(motion, dtype=np.float64)
    if x.ndim != 2 or len(x) == 0:
        raise ValueError(f"a motion must be [T, F] with T >= 1, got shape {x.shape}")
    half = window // 2
    padded = np.pad(x, ((half, half), (0, 0)), mode="edge")
    views = sliding_window_view(padded, window, axis=0)  # [T, F, window]
    speed = np.abs(np.diff(views, axis=-1)).mean(-1)
    return np.concatenate([views.mean(-1), views.std(-1), speed, views.max(-1) - views.min(-1)], axis=1)


def runs(labels: Sequence[str], min_run: int = 5) -> list[tuple[str, int]]:
    """(label, length) of the runs of equal labels, runs shorter than ``min_run`` merged into the
    longer neighbour (repeatedly, shortest first), equal neighbours joined."""
    out: list[list] = []
    for label in labels:
        if out and out[-1][0] == label:
            out[-1][1] += 1
        else:
            out.append([label, 1])
    while len(out) > 1:
        k = min(range(len(out)), key=lambda i: out[i][1])
        if out[k][1] >= min_run:
            break
        left = out[k - 1][1] if k > 0 else -1
        right = out[k + 1][1] if k + 1 < len(out) else -1
        target = k - 1 if left >= right else k + 1
        out[target][1] += out[k][1]
        del out[k]
        merged: list[list] = []
        for label, n in out:
            if merged and merged[-1][0] == label:
                merged[-1][1] += n
            else:
                merged.append([label, n])
        out = merged
    return [(str(label), int(n)) for label, n in out]


class StepReader:
    """Fit on recorded motions with a kind per frame, then read any motion as its ordered steps."""

    def __init__(self, window: int = 11, smooth: int = 7, min_run: int = 8, trees: int = 100, seed: int = 0,
                 stride: int = 2) -> None:  # fmt: skip
        self.window, self.smooth, self.min_run, self.stride = window, smooth, min_run, stride
        self.forest = RandomForestClassifier(n_estimators=trees, random_state=seed, n_jobs=1, min_samples_leaf=2)

    def fit(self, motions: Sequence[np.ndarray], frame_labels: Sequence[Sequence[str]]) -> StepReader:
        """:param frame_labels: per motion a kind for each of its frames; every ``stride``-th frame
        trains the forest."""
        if len(motions) != len(frame_labels) or not motions:
            raise ValueError(f"need a label list per motion (and some motions), got {len(motions)} and "
                             f"{len(frame_labels)}")  # fmt: skip
        features, labels = [], []
        for motion, frames in zip(motions, frame_labels, strict=True):
            if len(frames) != len(motion):
                raise ValueError(f"{len(frames)} labels for a motion of {len(motion)} frames")
            features.append(window_features(motion, self.window)[:: self.stride])
            labels += list(frames)[:: self.stride]
        self.forest.fit(np.concatenate(features), labels)
        return self

    def frame_kinds(self, motion: np.ndarray) -> list[str]:
        """The smoothed kind of every frame of a [T, F] motion."""
        raw = self.forest.predict(window_features(motion, self.window))
        half, n = self.smooth // 2, len(raw)
        smoothed = []
        for t in range(n):
            values, counts = np.unique(raw[max(0, t - half) : t + half + 1], return_counts=True)
            smoothed.append(str(values[int(np.argmax(counts))]))
        return smoothed

    def read(self, motion: np.ndarray) -> list[str]:
        """The motion's steps in order, ``["walk", "turn", "walk"]``."""
        return [label for label, _ in runs(self.frame_kinds(motion), self.min_run)]
