"""Is the right motion among the W, and would a describer pick it (research/step_ranks.py): the
figures of a small case, and the describer's sentence score against its own beam search."""

import pytest
import torch

from m2l_l2m.research.step_ranks import rank_figures, sentence_log_probs


def test_the_figures_count_each_rank_any_rank_and_the_rank_the_scores_pick():
    rows = [
        {"held_out": False, "right": [True, False, False], "scores": [-1.0, -2.0, -3.0]},
        {"held_out": False, "right": [False, False, True], "scores": [-1.0, -2.0, -0.5]},
        {"held_out": False, "right": [False, True, False], "scores": [-1.0, -2.0, -3.0]},
        {"held_out": False, "right": [False, False, False], "scores": [-1.0, -2.0, -3.0]},
        {"held_out": True, "right": [True, True, False], "scores": [-4.0, -2.0, -3.0]},
    ]
    figures = rank_figures(rows)
    assert figures["seen"] == {"n": 4, "by_rank": [0.25, 0.25, 0.25], "any": 0.75, "reranked": 0.5}
    assert figures["held_out"] == {"n": 1, "by_rank": [1.0, 1.0, 0.0], "any": 1.0, "reranked": 1.0}
    assert rank_figures([])["held_out"] == {"n": 0, "by_rank": [], "any": None, "reranked": None}


def test_the_sentence_score_is_the_log_probability_the_beam_search_gives_its_description(smoke_run):
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.lit.loading import load_module

    describer = load_module(resolve_checkpoint_path(str(smoke_run["run"])), "m2l")
    describer.eval()
    features = len(describer.norm.mean)
    motions = torch.randn(2, 30, features + 1, generator=torch.Generator().manual_seed(0))
    motions[..., -1] = 1.0
    lengths = torch.tensor([30, 22])
    ranked = describer.describe(motions, lengths)
    for i in range(2):
        best = ranked[i][0]
        score = sentence_log_probs(describer, motions[i : i + 1], lengths[i : i + 1], best.text)
        assert score.shape == (1,) and float(score[0]) == pytest.approx(best.log_prob, abs=1e-4)
    last = sentence_log_probs(describer, motions[:1], lengths[:1], ranked[0][-1].text)
    assert float(last[0]) == pytest.approx(ranked[0][-1].log_prob, abs=1e-4)
    assert ranked[0][-1].log_prob <= ranked[0][0].log_prob
