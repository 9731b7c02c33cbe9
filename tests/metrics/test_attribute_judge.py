"""The judge of a step's side and direction (metrics/attribute_judge.py), fit on small made-up motions."""

import numpy as np
import pytest

from m2l_l2m.metrics.attribute_judge import AttributeJudge


def arm(side: str, rng: np.random.Generator) -> np.ndarray:
    """A [12, 2] motion whose first joint moves for a left arm, the second for a right."""
    motion = rng.normal(0.0, 0.05, size=(12, 2))
    motion[:, 0 if side == "left" else 1] += np.sin(np.linspace(0, 6, 12))
    return motion


def fitted() -> AttributeJudge:
    rng = np.random.default_rng(0)
    sides = ["left", "right"] * 10
    motions = [arm(s, rng) for s in sides] + [rng.normal(size=(12, 2)) for _ in range(4)]
    kinds = ["wave"] * 20 + ["walk"] * 4
    attributes = [{"side": s, "direction": None} for s in sides] + [{"side": None, "direction": "forward"}] * 4
    return AttributeJudge(trees=20).fit(motions, kinds, attributes)


def test_the_side_of_a_kind_is_read_from_the_motion():
    judge, rng = fitted(), np.random.default_rng(1)
    assert judge.predict(arm("left", rng), "wave", "side") == "left"
    assert judge.predict(arm("right", rng), "wave", "side") == "right"


def test_one_value_seen_is_that_value_and_an_unseen_kind_or_attribute_is_none():
    judge = fitted()
    assert judge.predict(np.zeros((5, 2)), "walk", "direction") == "forward"
    assert judge.judges("walk", "direction") and not judge.judges("walk", "side")
    assert judge.predict(np.zeros((5, 2)), "walk", "side") is None
    assert judge.predict(np.zeros((5, 2)), "kick", "side") is None


def test_motions_kinds_and_attributes_must_be_as_many():
    with pytest.raises(ValueError, match="as many kinds and attributes as motions"):
        AttributeJudge().fit([np.zeros((3, 2))], ["wave", "walk"], [{"side": "left"}])
    with pytest.raises(ValueError, match="as many"):
        AttributeJudge().fit([], [], [])


def test_the_recorded_examples_are_the_motions_of_one_action_and_each_step_cut_at_its_span():
    from types import SimpleNamespace

    import torch

    from m2l_l2m.evaluation.kind_judging import recorded_attribute_examples

    steps = [{"kind": "walk", "side": None, "direction": "left", "span": [0, 300]},
             {"kind": "wave", "side": "right", "direction": None, "span": [280, 600]}]  # fmt: skip
    meta = [{"synthetic": {"kind": "kick", "side": "left", "direction": None}},
            {"synthetic": {"kind": "walk+wave", "side": None, "direction": None, "steps": steps}}]  # fmt: skip
    joints = [torch.arange(400.0)[:, None].repeat(1, 2), torch.arange(600.0)[:, None].repeat(1, 2)]
    corpus = SimpleNamespace(splits={"train": [0, 1]}, meta=meta, joints=joints, motion_ids=["a", "b"])
    motions, kinds, attributes = recorded_attribute_examples(SimpleNamespace(corpus=corpus, factor=10), "train")
    assert kinds == ["kick", "walk", "wave"]
    assert [m.shape[0] for m in motions] == [40, 30, 32]  # the wave from frame 280 (28 at 10 Hz) to the end
    assert motions[2][0, 0] == 280.0
    assert attributes == [{"side": "left", "direction": None}, {"side": None, "direction": "left"},
                          {"side": "right", "direction": None}]  # fmt: skip
    corpus.meta = [{}, meta[1]]
    with pytest.raises(ValueError, match="motion a has no synthetic truth"):
        recorded_attribute_examples(SimpleNamespace(corpus=corpus, factor=10), "train")
