"""The two step heads together (``model.net.step_head_target=kinds_starts``): per frame the logits
of its step's kind and a logit that a step starts there, from one hidden layer over what the head
reads, each trained with its own loss (:func:`~m2l_l2m.models.step_kinds.step_kind_loss`,
:func:`~m2l_l2m.models.step_boundaries.step_start_loss`). A motion is cut by the kinds'
segmentation (:func:`~m2l_l2m.models.step_kinds.segment_cuts`) where each cut also gains
``start_weight`` times the start logit (the log odds of a start) at its frame: a change of kind
where no step starts costs more, a short step whose start is plain costs less.
"""

from __future__ import annotations

import torch

from m2l_l2m.models.step_boundaries import step_start_loss
from m2l_l2m.models.step_kinds import StepKindHead, segment_cuts, step_kind_loss

START_WEIGHT = 1.0
"""The weight of a cut's start logit in the segmentation beside the kinds' log probabilities."""


class KindStartHead(StepKindHead):
    """[B, T, K + 1] per frame: K ``kinds`` logits of its step's kind, then the logit that a step
    after the first starts there; ``reads`` as :class:`~m2l_l2m.models.step_kinds.StepKindHead`,
    whose layers it has with one output more."""

    target = "kinds_starts"

    def __init__(
        self, context_size: int, kinds: int, reads: str = "encoder", motion_features: int = 0, units: int = 64,
        balanced: bool = False,
    ) -> None:  # fmt: skip
        super().__init__(context_size, kinds + 1, reads, motion_features, units, balanced)
        self.start_weight = START_WEIGHT

    def cuts(self, outputs: torch.Tensor) -> list[int]:
        """The cuts of one motion from its outputs [T, K + 1]."""
        outputs = outputs.float()
        log_probs = torch.log_softmax(outputs[:, :-1], dim=-1).cpu().numpy()
        cut_scores = (self.start_weight * outputs[:, -1]).cpu().numpy()
        return segment_cuts(log_probs, self.shortest, self.penalty, cut_scores)

    def loss(
        self, outputs: torch.Tensor, starts: torch.Tensor, kinds: torch.Tensor, mask: torch.Tensor
    ) -> torch.Tensor:
        """The kinds' cross entropy plus the starts' weighted binary cross entropy: outputs [B, T, K + 1],
        0/1 ``starts`` [B, T], ``kinds`` [B, T] (-1 where unknown), ``mask`` [B, T] True at real frames."""
        kinds_loss = step_kind_loss(outputs[..., :-1], kinds, self.balanced)
        return kinds_loss + step_start_loss(outputs[..., -1], starts, mask)
