"""Joint trajectories of generated motions against the recorded one (the paper's figure 3 style)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from m2l_l2m.analysis.figures import pyplot, save_figure
from m2l_l2m.data.joints import JOINT_SUFFIX

FIGURE_JOINTS = ("LHx", "RHx", "LKx", "RKx", "LSx", "RSx", "LEx", "REx", "BTx")


def plot_trajectories(
    generated: Sequence[np.ndarray],
    joint_names: Sequence[str],
    path: str | Path,
    title: str = "",
    reference: np.ndarray | None = None,
    joints: Sequence[str] = FIGURE_JOINTS,
    rate: float = 10.0,
) -> Path:
    """One panel per joint: each ranked generated motion (rank 1 darkest) and, dashed, the recording.

    :param generated: W motions, each [T_k, J] joint angles in radians, best first.
    :param reference: [T, J] radians, or None.
    :param joint_names: the J names (with or without the ``_joint`` suffix).
    :param joints: short names to plot; those missing from ``joint_names`` are left out.
    """
    plt = pyplot()
    joint_names = [n.removesuffix(JOINT_SUFFIX) for n in joint_names]  # "LKx_joint" -> "LKx"
    names = [j for j in joints if j in joint_names]
    if not names:
        raise ValueError(f"none of the joints {list(joints)} is among the motion's joints")
    cols = 3
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.3 * rows), sharex=True, squeeze=False)
    shades = plt.get_cmap("Blues")
    for ax, name in zip(axes.flat, names):
        j = list(joint_names).index(name)
        for k in reversed(range(len(generated))):  # rank 1 drawn last, on top
            motion = generated[k]
            colour = shades(0.95 - 0.6 * k / max(1, len(generated) - 1))
            ax.plot(np.arange(len(motion)) / rate, motion[:, j], color=colour, lw=1.6 if k == 0 else 0.9,
                    label=f"rank {k + 1}", zorder=3 if k == 0 else 2)  # fmt: skip
        if reference is not None:
            ax.plot(np.arange(len(reference)) / rate, reference[:, j], "k--", lw=1.0, label="recorded")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(names) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0][0].set_ylabel("angle [rad]")
    axes[0][0].legend(fontsize=6, loc="upper right")
    height = 2.3 * rows  # inches: fixed margins of about 0.5 inch at the bottom and 0.65 at the top
    margins = {"left": 0.06, "right": 0.99, "bottom": 0.5 / height, "top": 1 - 0.65 / height, "wspace": 0.18,
               "hspace": 0.35}  # fmt: skip
    return save_figure(fig, path, title, dpi=90, margins=margins)
