"""Are features in the units an evaluator's statistics were computed in? The blocks of Guo et al.'s
feature vector (:mod:`m2l_l2m.data.humanml3d_features`) that carry the units, compared between the
column means of a set of motions and an evaluator's ``Mean.npy``.

A length scale shows in the root height and in the joints' positions about the root (``ric``); the
contact threshold's convention in the share of frames marked as foot contacts. The velocity blocks
are reported but not guarded: their means measure what the motions do (a set of waves hardly
travels), not the units.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from m2l_l2m.data.humanml3d_features import joints_of_width

SCALE_FACTOR = 1.5
"""Root height or ``ric`` more than this factor apart (either way) is a units warning."""
CONTACT_GAP = 0.25
"""Contact shares more than this apart (a share of frames, not a scale) is a units warning."""
GUARDED = ("root height", "ric")


def block_slices(width: int) -> dict[str, slice]:
    """The blocks of a feature vector of ``width`` = 12 J - 1 columns.

    :raises ValueError: for a width that is not Guo's layout.
    """
    joints = joints_of_width(width)
    if joints is None:
        raise ValueError(f"{width} features are not Guo et al.'s layout (12 J - 1 columns)")
    ric_end = 4 + 3 * (joints - 1)
    velocity_start = ric_end + 6 * (joints - 1)
    return {
        "root height": slice(3, 4),
        "ric": slice(4, ric_end),
        "root linear velocity": slice(1, 3),
        "local velocities": slice(velocity_start, velocity_start + 3 * joints),
        "foot contacts": slice(width - 4, width),
    }


def block_scales(column_means: np.ndarray) -> dict[str, float]:
    """[D] column means -> per block the mean of the columns' absolute means (the contacts: the share
    of frames marked as contacts)."""
    means = np.asarray(column_means, dtype=np.float64)
    return {name: float(np.abs(means[cut]).mean()) for name, cut in block_slices(len(means)).items()}


def column_means(motions: Iterable[np.ndarray]) -> np.ndarray:
    """[D] means over every frame of the [T, D] ``motions``."""
    total, frames = None, 0
    for motion in motions:
        values = np.asarray(motion, dtype=np.float64)
        total = values.sum(0) if total is None else total + values.sum(0)
        frames += len(values)
    if total is None or frames == 0:
        raise ValueError("no frames to take the means of")
    return total / frames


def units_warnings(generated_means: np.ndarray, reference_means: np.ndarray) -> list[str]:
    """One line per guarded block where the generated motions' column means [D] and an evaluator's
    ``Mean`` [D] disagree: root height or ``ric`` more than :data:`SCALE_FACTOR` apart, contact
    shares more than :data:`CONTACT_GAP` apart. Empty where the widths are not Guo's layout or differ;
    a block whose ``Mean`` is zero is not compared."""
    if len(generated_means) != len(reference_means) or joints_of_width(len(reference_means)) is None:
        return []
    made, expected = block_scales(generated_means), block_scales(reference_means)
    lines = []
    for block in GUARDED:
        if not expected[block]:
            continue  # a Mean of zeros (no statistics): nothing to compare with
        factor = made[block] / expected[block]
        if not 1 / SCALE_FACTOR <= factor <= SCALE_FACTOR:
            lines.append(f"the generated motions' {block} is {factor:.2f}x the evaluator's Mean ({made[block]:.4g} "
                         f"against {expected[block]:.4g}): not the units its features were computed in "
                         "(docs/data.md, 'Units of the export')")  # fmt: skip
    share, expected_share = made["foot contacts"], expected["foot contacts"]
    if abs(share - expected_share) > CONTACT_GAP:
        factor = share / expected_share if expected_share else float("inf")
        lines.append(f"the generated motions' foot contacts mark {share:.1%} of frames, {factor:.2f}x the "
                     f"evaluator's Mean ({expected_share:.1%}): another contact threshold or other units "
                     "(docs/data.md, 'Units of the export')")  # fmt: skip
    return lines
