import numpy as np
import pytest

from m2l_l2m.analysis.tsne import embed, keyword_direction, keyword_kind, labels_for


def test_keyword_kinds_and_directions_for_unlabelled_data():
    assert keyword_kind(["A person is walking forwards."]) == "walk"
    assert keyword_kind(["someone jogs", "a human runs"]) == "run"  # the first annotation with a keyword
    assert keyword_kind(["someone jogs"]) == "other"  # jog is no keyword kind
    assert keyword_kind(["The subject Waves."]) == "wave"
    assert keyword_direction(["a person walks backwards"]) == "backward"
    assert keyword_direction(["a person walks"]) is None


def test_labels_prefer_the_synthetic_truth():
    assert labels_for({"synthetic": {"kind": "kick", "direction": None}}, ["a person walks"]) == ("kick", None)
    assert labels_for({}, ["a person walks in a circle"]) == ("walk", "circle")


def test_embed_clamps_the_perplexity_below_the_sample_count():
    points = embed(np.random.default_rng(0).normal(size=(5, 8)).astype(np.float32))
    assert points.shape == (5, 2) and np.isfinite(points).all()
    with pytest.raises(ValueError, match="at least 3"):
        embed(np.zeros((2, 8), np.float32))
