"""The independent kind judge: trained on one synthetic corpus, it judges another (held out)."""

import random
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.synthetic import generate_release
from m2l_l2m.evaluation.kind_judging import recorded_motions
from m2l_l2m.metrics.kind_judge import KindJudge, kind_features, kind_fidelity


def _all_motions(release: Path) -> tuple[list[np.ndarray], list[str]]:
    dm = MotionLanguageDataModule(source="kitml", path=str(release), cache_dir=None, split_fractions=[1.0, 0.0, 0.0])
    dm.setup()
    return recorded_motions(dm, "train", offsets=(0, 5))


@pytest.fixture(scope="module")
def judged(tiny_release: Path, tmp_path_factory: pytest.TempPathFactory):
    """A judge fit on the tiny corpus (seed 0), and the motions of another tiny corpus (seed 1)."""
    motions, kinds = _all_motions(tiny_release)
    held_out = generate_release("tiny", 1, tmp_path_factory.mktemp("synthetic") / "tiny_seed1")
    other, other_kinds = _all_motions(held_out)
    return KindJudge().fit(motions, kinds), other[::2], other_kinds[::2]  # offset 0 of each motion


def test_a_generator_that_copies_recorded_motions_scores_high(judged):
    judge, motions, kinds = judged
    score = kind_fidelity(judge, [[m] for m in motions], kinds)
    assert score["rank1"] >= 0.7 and score["n"] == len(kinds) == 57


def test_a_generator_that_ignores_its_input_scores_at_chance(judged):
    judge, motions, kinds = judged
    same = kind_fidelity(judge, [[motions[0]] for _ in motions], kinds)
    assert len(same["predicted"]) == 1  # one motion, one verdict
    assert same["rank1"] <= max(Counter(kinds).values()) / len(kinds)  # no better than the commonest kind
    order = list(range(len(motions)))
    random.Random(0).shuffle(order)
    shuffled = kind_fidelity(judge, [[motions[i]] for i in order], kinds)
    assert shuffled["rank1"] < 0.2  # recorded motions, but of other sentences: chance is 1/13


def test_any_of_w_counts_a_right_motion_at_any_rank(judged):
    judge, motions, kinds = judged
    ranked = [[motions[0], m] for m in motions]  # the right motion at rank 2
    score = kind_fidelity(judge, ranked, kinds)
    assert score["any"] >= kind_fidelity(judge, [[m] for m in motions], kinds)["rank1"] > score["rank1"]


def test_features_and_errors():
    motion = np.array([[0.0, 1.0], [1.0, 1.0], [3.0, 1.0]])
    assert kind_features(motion).tolist() == pytest.approx([4 / 3, 1.0, np.std([0, 1, 3]), 0.0, 1.5, 0.0, 3.0, 0.0])
    assert kind_features(motion[:1])[4:6].tolist() == [0.0, 0.0]  # one frame: no velocity
    with pytest.raises(ValueError, match="must be"):
        kind_features(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="as many kinds as motions"):
        KindJudge().fit([motion], [])
    with pytest.raises(ValueError, match="2 inputs but 1 kinds"):
        kind_fidelity(KindJudge().fit([motion, motion], ["a", "b"]), [[motion], [motion]], ["a"])


def test_rank_spread_is_zero_for_identical_ranks_and_scaled_by_recordings():
    from m2l_l2m.metrics.kind_judge import kind_features, rank_spread

    a = np.zeros((10, 2))
    b = np.ones((10, 2))
    same = rank_spread([[a, a, a]], ["walk"], [a, b], ["walk", "walk"])
    assert same["ranks"] == 0.0 and same["ratio"] == 0.0
    distance = float(np.linalg.norm(kind_features(a) - kind_features(b)))
    apart = rank_spread([[a, b]], ["walk"], [a, b], ["walk", "walk"])
    assert apart["ranks"] == pytest.approx(distance) and apart["ratio"] == pytest.approx(1.0)
