"""Which step each frame belongs to (models/step_kinds.py): the head, its loss, the segmentation."""

import numpy as np
import pytest
import torch

from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage
from m2l_l2m.models.step_kinds import StepKindHead, segment_cuts, step_kind_loss
from m2l_l2m.models.step_kinds_starts import KindStartHead


def _log_probs(*runs: tuple[int, int, float], kinds: int = 3) -> np.ndarray:
    """[T, kinds] log probabilities: per run (frames, kind, its probability), the rest spread evenly."""
    rows = []
    for frames, kind, p in runs:
        row = np.full(kinds, (1 - p) / (kinds - 1))
        row[kind] = p
        rows += [row] * frames
    return np.log(np.array(rows))


def test_the_segmentation_cuts_where_the_kind_changes():
    assert segment_cuts(_log_probs((12, 0, 0.9), (15, 2, 0.9))) == [12]
    three = _log_probs((10, 0, 0.8), (9, 1, 0.8), (11, 2, 0.8))
    assert segment_cuts(three, penalty=5.0) == [10, 19]
    # the middle step explains its 9 frames better by 9 log 8 = 18.7 nats, less than the default's 20:
    # its frames join a neighbour (either, as they read both alike)
    assert segment_cuts(three) in ([10], [19])


def test_cut_scores_pay_for_a_cut_at_their_frame():
    three = _log_probs((10, 0, 0.8), (9, 1, 0.8), (11, 2, 0.8))  # the middle step gains 18.7 < 20 nats
    scores = np.full(30, -3.0)
    scores[10] = scores[19] = 3.0  # where the steps start: the middle step now pays for itself
    assert segment_cuts(three, cut_scores=scores) == [10, 19]
    scores[19] = -3.0  # no start at 19: the middle step joins the third
    assert segment_cuts(three, cut_scores=scores) == [10]
    weak = _log_probs((12, 0, 0.9), (10, 1, 0.4))
    assert segment_cuts(weak, cut_scores=np.zeros(22)) == segment_cuts(weak) == []


def test_the_segmentation_keeps_short_or_weak_changes_inside_one_step():
    # 4 frames of another kind: shorter than a step, not a cut
    assert segment_cuts(_log_probs((12, 0, 0.9), (4, 1, 0.9), (12, 0, 0.9))) == []
    # a second kind that explains its frames little better than the first does not pay the penalty
    weak = _log_probs((12, 0, 0.9), (10, 1, 0.4))
    assert segment_cuts(weak) == []
    assert segment_cuts(weak, penalty=0.5) == [12]
    # a step is never shorter than ``shortest``: the cut moves back into the first step
    assert segment_cuts(_log_probs((20, 0, 0.9), (10, 1, 0.9)), shortest=11) == [19]
    assert segment_cuts(_log_probs((10, 0, 0.9))) == []  # shorter than two steps


def test_the_kind_loss_reads_only_the_frames_with_a_kind():
    logits = torch.zeros(2, 4, 3)
    kinds = torch.tensor([[0, 1, -1, -1], [-1, -1, -1, -1]])
    assert step_kind_loss(logits, kinds).item() == pytest.approx(np.log(3))
    logits[0, 0, 0] = logits[0, 1, 1] = 20.0
    logits[0, 2, 2] = logits[1, :, 2] = -20.0  # frames without a kind: not counted
    assert step_kind_loss(logits, kinds).item() < 1e-6
    assert step_kind_loss(logits, torch.full((2, 4), -1)).item() == 0.0


@pytest.mark.parametrize(
    ("target", "head_class", "outputs"), [("kinds", StepKindHead, 15), ("kinds_starts", KindStartHead, 16)]
)
def test_the_describer_builds_the_kind_head_when_asked(target: str, head_class: type, outputs: int):
    head = StepKindHead(8, 5)
    assert head(torch.zeros(2, 7, 8), torch.zeros(2, 7, 3), torch.tensor([7, 3])).shape == (2, 7, 5)
    model = MotionToLanguage(M2LConfig(vocab_size=9, step_head=True, step_head_target=target, step_kinds=15))
    assert type(model.step_head) is head_class and model.step_head.out.out_features == outputs
    _, logits = model.teacher_forced(torch.zeros(2, 6, 45), torch.tensor([6, 4]), torch.ones(2, 3, dtype=torch.long))
    assert logits.shape == (2, 6, outputs)
    with pytest.raises(ValueError, match="step_head_target"):
        MotionToLanguage(M2LConfig(vocab_size=9, step_head=True, step_head_target="pairs"))
    with pytest.raises(ValueError, match=f"{target} needs the corpus's step kinds"):
        MotionToLanguage(M2LConfig(vocab_size=9, step_head=True, step_head_target=target))


def test_the_kind_head_reading_the_frames_ignores_the_encoder_outputs():
    torch.manual_seed(0)
    own = StepKindHead(8, 5, "frames", motion_features=3, units=4)
    assert own.hidden.in_features == 8 and own.rnn.input_size == 3  # 2 x 4 units: the width of its BiGRU
    motion, lengths = torch.randn(2, 7, 3), torch.tensor([7, 3])
    logits = own(torch.zeros(2, 7, 8), motion, lengths)
    assert logits.shape == (2, 7, 5)
    assert torch.equal(own(torch.randn(2, 7, 8), motion, lengths), logits)
    model = MotionToLanguage(
        M2LConfig(vocab_size=9, step_head=True, step_head_target="kinds", step_kinds=15, step_head_input="frames")
    )
    assert model.step_head.rnn.input_size == 45
    with pytest.raises(ValueError, match="step_head_input"):
        StepKindHead(8, 5, "words")


def test_the_head_cuts_at_its_own_settings():
    head = StepKindHead(4, 2)
    logits = torch.log(torch.tensor([[0.9, 0.1]] * 14 + [[0.1, 0.9]] * 12))
    assert head.cuts(logits) == [14]
    head.shortest = 13  # the second step is 12 frames: the cut moves back one frame
    assert head.cuts(logits) == [13]
    head.shortest, head.penalty = 8, 100.0
    assert head.cuts(logits) == []


def test_the_balanced_loss_weighs_each_kind_of_the_batch_alike():
    logits = torch.zeros(1, 5, 3)
    logits[0, :4, 0] = 4.0  # four frames of kind 0, read right; one of kind 1, read as kind 0
    kinds = torch.tensor([[0, 0, 0, 0, 1]])
    right, wrong = [torch.nn.functional.cross_entropy(logits[0, i : i + 1], kinds[0, i : i + 1]).item() for i in (0, 4)]
    assert step_kind_loss(logits, kinds).item() == pytest.approx((4 * right + wrong) / 5)
    assert step_kind_loss(logits, kinds, balanced=True).item() == pytest.approx((right + wrong) / 2)
    padded = torch.tensor([[0, 0, 0, 0, -1]])  # a kind with no frame is not a kind of the batch
    assert step_kind_loss(logits, padded, balanced=True).item() == pytest.approx(right)


def test_the_factory_gives_a_kind_head_the_balanced_loss_where_asked():
    from m2l_l2m.models.m2l import M2LConfig
    from m2l_l2m.models.step_heads import build_step_head

    cfg = dict(vocab_size=9, step_head=True, step_kinds=4)
    for target in ("kinds", "kinds_starts"):
        assert build_step_head(M2LConfig(**cfg, step_head_target=target, step_kind_balance=True)).balanced
        assert not build_step_head(M2LConfig(**cfg, step_head_target=target)).balanced
