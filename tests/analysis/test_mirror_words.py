"""The mirror swap of ``m2l analyze generation``: side and direction words swapped for their mirrors."""

import torch

from m2l_l2m.analysis.generation import _mirror_summary, mirror_word_ids

VOCAB = ["<pad>", "<sos>", "<eos>", "<unk>", "a", "person", "walks", "forward", "backwards", "left", "right", "hand"]


def _ids(sentence: str) -> list[int]:
    return [VOCAB.index(w) for w in sentence.split()]


def test_sides_and_directions_are_swapped_and_the_rest_kept():
    words = torch.tensor([_ids("a person walks forward <pad>"), _ids("a person walks left hand"),
                          _ids("a person walks <pad> <pad>"), _ids("a person walks backwards right")])  # fmt: skip
    mirrored, named = mirror_word_ids(words, VOCAB)
    # "forward" has no "backward" here: it stays; "backwards" has no "forwards": it stays too
    assert mirrored.tolist() == [_ids("a person walks forward <pad>"), _ids("a person walks right hand"),
                                 _ids("a person walks <pad> <pad>"), _ids("a person walks backwards left")]  # fmt: skip
    assert named.tolist() == [False, True, False, True]


def test_the_summary_is_per_frame_over_all_and_per_kind():
    wave = {"own": -10.0, "mirrored": -30.0, "frames": 5, "sentences": 1, "context_change": 0.6}
    turn = {"own": -20.0, "mirrored": -20.0, "frames": 5, "sentences": 2, "context_change": 0.3}
    summary = _mirror_summary({"wave": wave, "turn": turn})
    assert summary["sentences"] == 3 and summary["gap"] == 2.0  # (-30 + 50) / 10 frames
    assert summary["context_change"] == 0.3 and summary["per_kind"]["turn"]["context_change"] == 0.15
    assert list(summary["per_kind"]) == ["turn", "wave"]
    assert summary["per_kind"]["wave"]["gap"] == 4.0 and summary["per_kind"]["turn"]["gap"] == 0.0
    assert _mirror_summary({})["gap"] is None
