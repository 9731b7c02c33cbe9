"""Stick-figure pictures of motions: animations (GIF, MP4) and filmstrips (PNG), side by side.

Headless: matplotlib's Agg backend, GIF through Pillow, MP4 through ffmpeg where it is installed.
Every clip plays at its own speed; one that ends before the others holds its last pose.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from m2l_l2m.data.kinematics import BONES, POINT_INDEX, forward_kinematics
from m2l_l2m.data.mmm import MMMMotion
from m2l_l2m.errors import MissingToolError, UsageError

_LEFT, _RIGHT, _CENTRE = "#1f77b4", "#d62728", "#333333"


@dataclass(frozen=True)
class StepSpan:
    """One step of a motion: its label (``turn``, ``walk forward``) and its start and end in seconds."""

    label: str
    start: float
    end: float


@dataclass
class MotionClip:
    """One figure to draw.

    :ivar positions: [T, P, 3] metres (:func:`~m2l_l2m.data.kinematics.forward_kinematics`).
    :ivar frame_rate: frames per second of ``positions``.
    :ivar title: shown above the figure.
    :ivar steps: the motion's steps in order, for a filmstrip's timeline (none: no timeline).
    """

    positions: np.ndarray
    frame_rate: float
    title: str = ""
    steps: tuple[StepSpan, ...] = ()

    @property
    def duration(self) -> float:
        return self.positions.shape[0] / self.frame_rate

    def step_at(self, seconds: float) -> str:
        """The label of the step under ``seconds`` ("" where none is)."""
        return next((s.label for s in self.steps if s.start <= seconds < s.end), "")


def clip_from_mmm(
    motion: MMMMotion, title: str = "", height: float | None = None, face_camera: bool = True
) -> MotionClip:
    """A clip of an MMM motion. A root position that is zero in every frame (as in the files that
    ``m2l generate`` writes, which have no root trajectory) counts as none: the figure stands in place.

    :param face_camera: turn and move the whole motion about the vertical so that in its first frame
        the pelvis is above the origin and the body faces +y, where the camera looks from.
    """
    root = motion.root_position
    if root is not None and not np.any(root):
        root = None
    positions = forward_kinematics(
        motion.joint_angles, motion.joint_names, root, motion.root_rotation if root is not None else None,
        height if height is not None else motion.height,
    )  # fmt: skip
    if face_camera:
        positions = facing_first_frame(positions)
    return MotionClip(positions, motion.frame_rate, title)


def clip_from_angles(angles: np.ndarray, joint_names: Sequence[str], rate: float = 10.0, title: str = "") -> MotionClip:
    """A clip of bare joint angles [T, J] in radians at ``rate`` Hz (no root: the figure stands in place)."""
    return MotionClip(facing_first_frame(forward_kinematics(angles, joint_names)), rate, title)


def facing_first_frame(positions: np.ndarray) -> np.ndarray:
    """[T, P, 3] positions turned about z and moved in x, y so that in frame 0 the pelvis is over the
    origin and the hips' left-to-right line points along +x (the body faces +y)."""
    across = positions[0, POINT_INDEX["right_hip"], :2] - positions[0, POINT_INDEX["left_hip"], :2]
    angle = -math.atan2(across[1], across[0])
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shifted = positions - np.array([*positions[0, POINT_INDEX["pelvis"], :2], 0.0])
    return shifted @ turn.T


def frame_count(clips: Sequence[MotionClip], fps: float) -> int:
    """Frames of an animation of the clips at ``fps``: the longest duration times fps, at least 1."""
    return max(1, round(max(c.duration for c in clips) * fps))


def _pose_at(clip: MotionClip, seconds: float) -> np.ndarray:
    index = min(int(round(seconds * clip.frame_rate)), clip.positions.shape[0] - 1)
    return clip.positions[index]


def _bone_colour(child: int) -> str:
    name = next(n for n, i in POINT_INDEX.items() if i == child)
    return _LEFT if name.startswith("left") else _RIGHT if name.startswith("right") else _CENTRE


_BONE_COLOURS = [_bone_colour(child) for _, child in BONES]
_BONE_ENDS = np.array(BONES)  # [bones, 2] point indices: pose[_BONE_ENDS] is [bones, 2, 3] segments


def _floor_grid(centre: np.ndarray, half: float) -> np.ndarray:
    """[lines, 2, 3] segments of a 0.5 m floor grid (z = 0) covering the square around ``centre``."""
    low, high = np.floor(centre[:2] - half), np.ceil(centre[:2] + half)
    xs, ys = np.arange(low[0], high[0] + 0.01, 0.5), np.arange(low[1], high[1] + 0.01, 0.5)
    along_y = [[[x, low[1], 0.0], [x, high[1], 0.0]] for x in xs]
    along_x = [[[low[0], y, 0.0], [high[0], y, 0.0]] for y in ys]
    return np.array(along_y + along_x)


def _limits(clip: MotionClip) -> tuple[np.ndarray, float]:
    """Centre and half-size of a cube holding the whole motion (a fixed camera)."""
    low, high = clip.positions.reshape(-1, 3).min(0), clip.positions.reshape(-1, 3).max(0)
    low[2] = min(low[2], 0.0)
    centre = (low + high) / 2
    half = max(float((high - low).max()) / 2, 0.6) * 1.05
    return centre, half


def _following(clip: MotionClip, frame: int) -> tuple[np.ndarray, float]:
    """Centre and half-size of a cube around one frame's pose, as large as the body gets in any frame
    (a camera that follows the figure, so that a long walk does not shrink it to a dot)."""
    spans = clip.positions.max(1) - clip.positions.min(1)  # [T, 3]
    half = max(float(spans.max()) / 2, 0.6) * 1.05
    centre = clip.positions[frame].mean(0)
    centre[:2] = clip.positions[frame, POINT_INDEX["pelvis"], :2]
    return centre, half


def _setup_axes(ax, clip: MotionClip, view: tuple[np.ndarray, float] | None = None) -> None:  # noqa: ANN001
    """Limits, camera, floor grid and title of one figure's 3-D axes; ``view`` (centre, half-size)
    instead of the cube that holds the whole motion."""
    centre, half = view if view is not None else _limits(clip)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(0.0, 2 * half)
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    ax.view_init(elev=15, azim=60)  # in front of a body facing +y, to its right
    ax.set_axis_off()
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    ax.add_collection3d(Line3DCollection(_floor_grid(centre, half), colors="#cccccc", linewidths=0.5))
    if clip.title:
        ax.set_title(clip.title, fontsize=9, wrap=True)


class _Figure:
    """The lines of one clip's figure, updated in place for each animation frame."""

    def __init__(self, ax, clip: MotionClip) -> None:  # noqa: ANN001
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        self.clip = clip
        # one collection for all bones (and one for the floor): a line artist per bone made drawing
        # a filmstrip panel 3x slower
        self.bones = Line3DCollection(np.zeros((len(BONES), 2, 3)), colors=_BONE_COLOURS, linewidths=2.0,
                                      capstyle="round")  # fmt: skip
        ax.add_collection3d(self.bones)
        self.trace = ax.plot([], [], [], color="#2ca02c", lw=1.0, alpha=0.8)[0]
        pelvis = clip.positions[:, POINT_INDEX["pelvis"]]
        self.ground_path = pelvis[:, :2]

    def draw(self, seconds: float) -> None:
        pose = _pose_at(self.clip, seconds)
        self.bones.set_segments(pose[_BONE_ENDS])
        upto = min(int(round(seconds * self.clip.frame_rate)), len(self.ground_path) - 1) + 1
        path = self.ground_path[:upto]
        self.trace.set_data_3d(path[:, 0], path[:, 1], np.zeros(len(path)))


def _figure(columns: int, rows: int = 1, size: float = 3.2):  # noqa: ANN202 - matplotlib Figure
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.figure(figsize=(size * columns, size * rows + 0.3), dpi=100)


_STEP_COLOURS = ("#8dd3c7", "#fdb462", "#bebada", "#fb8072", "#80b1d3")


def _draw_timeline(ax, clip: MotionClip, times: Sequence[float]) -> None:  # noqa: ANN001 - matplotlib Axes
    """The clip's steps as coloured spans with their labels, a line at each boundary between two
    steps and a tick at each pose of the strip."""
    ax.set_xlim(0, clip.duration)
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    for k, step in enumerate(clip.steps):
        ax.axvspan(step.start, step.end, color=_STEP_COLOURS[k % len(_STEP_COLOURS)], alpha=0.8, lw=0)
        ax.text((step.start + step.end) / 2, 0.5, step.label, ha="center", va="center", fontsize=7)
        if k:
            ax.axvline(step.start, color="black", lw=1.2)
    ax.plot(times, [0.08] * len(times), "k^", markersize=4)
    ax.tick_params(axis="x", labelsize=6, pad=1)
    ax.set_xlabel("s" if clip.steps else "s (no steps given)", fontsize=6, labelpad=0)


def render_animation(clips: Sequence[MotionClip], out: str | Path, fps: float = 10.0) -> Path:
    """Animate the clips side by side into ``out`` (``.gif`` or ``.mp4``) at ``fps`` frames per
    second of real time, :func:`frame_count` frames in all.

    :raises UsageError: (a ValueError) for another suffix, no clips or fps <= 0.
    :raises MissingToolError: (a RuntimeError) for ``.mp4`` when ffmpeg is not installed.
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise UsageError(f"can write .gif or .mp4 animations, not {out.name!r}")
    if not clips:
        raise UsageError("nothing to render: no motions given")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise MissingToolError(
            "writing .mp4 needs ffmpeg, which is not installed (apt-get install ffmpeg); write .gif instead"
        )
    fig = _figure(len(clips))
    figures = []
    for k, clip in enumerate(clips):
        ax = fig.add_subplot(1, len(clips), k + 1, projection="3d")
        _setup_axes(ax, clip)
        figures.append(_Figure(ax, clip))
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.9, wspace=0)

    def update(frame: int) -> list:
        for f in figures:
            f.draw(frame / fps)
        return []

    frames = frame_count(clips, fps)
    anim = animation.FuncAnimation(fig, update, frames=frames, interval=1000 / fps, blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    try:
        anim.save(tmp, writer=writer)
        tmp.replace(out)
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)
    return out


def render_filmstrip(clips: Sequence[MotionClip], out: str | Path, frames: int = 6) -> Path:
    """A PNG with one row per clip and ``frames`` poses per row, evenly spaced over each clip
    (first and last pose included), the time under each; each panel's camera is centred on that
    pose, the path walked so far drawn on the floor. Where a clip has ``steps``, each pose's time
    names its step and a timeline under the row shows the steps' spans, their boundaries and the
    poses' times."""
    import matplotlib.pyplot as plt

    if not clips:
        raise UsageError("nothing to render: no motions given")
    if frames < 1:
        raise UsageError(f"a filmstrip needs at least one frame, got {frames}")
    out = Path(out)
    timelines = any(c.steps for c in clips)
    fig = _figure(frames, len(clips), size=2.4)
    if timelines:
        fig.set_size_inches(fig.get_figwidth(), fig.get_figheight() + 0.45 * len(clips))
    per_row = 2 if timelines else 1
    grid = fig.add_gridspec(len(clips) * per_row, frames, height_ratios=[1, 0.16] * len(clips) if timelines else None,
                            left=0, right=1, bottom=0.02, top=0.95, wspace=0, hspace=0.15)  # fmt: skip
    for row, clip in enumerate(clips):
        last = clip.positions.shape[0] - 1
        times = [round(col * last / max(frames - 1, 1)) / clip.frame_rate for col in range(frames)]
        for col, seconds in enumerate(times):
            ax = fig.add_subplot(grid[row * per_row, col], projection="3d")
            index = round(seconds * clip.frame_rate)
            _setup_axes(ax, MotionClip(clip.positions, clip.frame_rate, ""), view=_following(clip, index))
            _Figure(ax, clip).draw(seconds)
            step = clip.step_at(seconds)
            label = f"{seconds:.1f} s" + (f" · {step}" if step else "")
            ax.text2D(0.5, 0.02, label, transform=ax.transAxes, ha="center", fontsize=7)
            if col == 0 and clip.title:
                ax.text2D(0.03, 1.0, clip.title, transform=ax.transAxes, ha="left", va="bottom", fontsize=8)
        if timelines:
            _draw_timeline(fig.add_subplot(grid[row * per_row + 1, :]), clip, times)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out
