"""The step reader: window features, runs, a reader fit on scripted motions, and the frame labels
of recorded motions of several steps."""

import numpy as np
import pytest

from m2l_l2m.evaluation.kind_judging import frame_kinds
from m2l_l2m.metrics.step_reader import StepReader, runs, window_features


def test_window_features_of_a_ramp():
    ramp = np.arange(10, dtype=np.float64)[:, None]  # one feature rising 1 a frame
    f = window_features(ramp, window=3)
    assert f.shape == (10, 4)
    np.testing.assert_allclose(f[5], [5.0, np.std([4, 5, 6]), 1.0, 2.0])
    np.testing.assert_allclose(f[0], [1 / 3, np.std([0, 0, 1]), 0.5, 1.0])  # the edge repeated
    with pytest.raises(ValueError, match=r"\[T, F\]"):
        window_features(np.zeros(4))


def test_short_runs_go_to_their_longer_neighbour():
    assert runs(list("aaaaabbaaaaa"), min_run=3) == [("a", 12)]
    assert runs(list("aaaaaabbbbbbbcc"), min_run=3) == [("a", 6), ("b", 9)]
    assert runs(list("aaaaa") + list("bbbbb"), min_run=5) == [("a", 5), ("b", 5)]
    assert runs(list("ab"), min_run=5) == [("b", 2)]  # the first of two equal runs goes to the other
    assert runs([], min_run=3) == []


def _scripted(kinds: list[str], seconds: int = 3, seed: int = 0) -> tuple[np.ndarray, list[str]]:
    """A motion whose steps are still (0), slow (0.5 Hz) and fast (2 Hz) swings of one feature."""
    rng = np.random.default_rng(seed)
    freq = {"still": 0.0, "slow": 0.5, "fast": 2.0}
    parts, labels = [], []
    for kind in kinds:
        t = np.arange(seconds * 10) / 10
        parts.append(np.stack([np.sin(2 * np.pi * freq[kind] * t), np.full_like(t, freq[kind])], 1))
        labels += [kind] * len(t)
    return np.concatenate(parts) + rng.normal(0, 0.05, (len(labels), 2)), labels


def test_a_reader_fit_on_scripted_steps_reads_orders_it_never_saw():
    train = [_scripted(k, seed=i) for i, k in enumerate([["still", "slow"], ["slow", "fast"], ["fast"], ["still"]] * 3)]
    reader = StepReader(trees=20).fit([m for m, _ in train], [labels for _, labels in train])
    for order in (["fast", "still"], ["slow", "still", "fast"], ["slow"]):
        motion, _ = _scripted(order, seed=99)
        assert reader.read(motion) == order
    with pytest.raises(ValueError, match="labels for a motion"):
        StepReader().fit([np.zeros((5, 2))], [["a"] * 4])


def test_frame_kinds_follow_the_spans_of_the_steps():
    truth = {"kind": "walk+turn", "steps": [{"kind": "walk", "span": [50, 300]}, {"kind": "turn", "span": [270, 500]}]}
    kinds = frame_kinds(truth, 60, factor=10)
    assert kinds[:27] == ["walk"] * 27  # before the first span too
    assert kinds[27:] == ["turn"] * 33  # the later step where two overlap (270-300), and after the last
    assert frame_kinds({"kind": "wave"}, 4) == ["wave"] * 4
