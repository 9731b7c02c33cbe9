"""Stick-figure animations and filmstrips: frame counts, image sizes, files Pillow opens, clear errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import REAL_MMM
from PIL import Image

from m2l_l2m.analysis.render import (
    MotionClip,
    StepSpan,
    clip_from_mmm,
    facing_first_frame,
    frame_count,
    render_animation,
    render_filmstrip,
)
from m2l_l2m.cli.main import main
from m2l_l2m.data.joints import KITML_JOINTS, KITML_JOINTS_SHORT
from m2l_l2m.data.kinematics import POINT_INDEX, forward_kinematics
from m2l_l2m.data.mmm import MMMMotion, read_mmm, write_mmm


def _walking_in_place(seconds: float, rate: float = 100.0) -> MMMMotion:
    """The legs swing apart steadily: every frame differs (a GIF merges identical frames)."""
    frames = int(round(seconds * rate))
    t = np.arange(frames) / rate
    q = np.zeros((frames, len(KITML_JOINTS)), np.float32)
    q[:, KITML_JOINTS_SHORT.index("LHx")] = 0.5 * t
    q[:, KITML_JOINTS_SHORT.index("RHx")] = -0.5 * t
    zeros = np.zeros((frames, 3))
    return MMMMotion(list(KITML_JOINTS), q, t, root_position=zeros, root_rotation=zeros)


def test_gif_has_duration_times_fps_frames_side_by_side(tmp_path: Path) -> None:
    long, short = clip_from_mmm(_walking_in_place(1.5), "long"), clip_from_mmm(_walking_in_place(0.8), "short")
    assert frame_count([long, short], fps=10) == 15
    out = render_animation([long, short], tmp_path / "two.gif", fps=10)
    with Image.open(out) as gif:
        assert gif.n_frames == 15
        assert gif.size == (640, 350)  # two 3.2 x 3.5 inch panels at 100 dpi
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
    assert sum(durations) == 1500  # ms: the longer motion plays in real time
    assert not list(tmp_path.glob(".*partial*"))


def test_filmstrip_png_has_one_row_per_motion(tmp_path: Path) -> None:
    clips = [clip_from_mmm(read_mmm(REAL_MMM), "real 00001"), clip_from_mmm(_walking_in_place(1.0), "in place")]
    out = render_filmstrip(clips, tmp_path / "strip.png", frames=4)
    with Image.open(out) as png:
        assert png.size == (960, 510)  # 4 x 2.4 inch columns, 2 x 2.4 + 0.3 inch rows at 100 dpi
        pixels = np.asarray(png.convert("RGB")).reshape(-1, 3).astype(int)
    # the bones are drawn in their side's colour (left blue, right red) and the floor grid in grey
    for colour in ("#1f77b4", "#d62728", "#cccccc"):
        rgb = np.array([int(colour[k : k + 2], 16) for k in (1, 3, 5)])
        assert (np.abs(pixels - rgb).max(1) <= 8).sum() > 200, colour


def test_filmstrip_with_steps_draws_a_timeline_of_their_spans(tmp_path: Path) -> None:
    steps = (StepSpan("walk", 0.0, 0.6), StepSpan("turn", 0.6, 1.0))
    clip = clip_from_mmm(_walking_in_place(1.0), "two steps")
    assert clip.step_at(0.3) == "" and MotionClip(clip.positions, 100.0, steps=steps).step_at(0.7) == "turn"
    clip.steps = steps
    out = render_filmstrip([clip], tmp_path / "steps.png", frames=3)
    with Image.open(out) as png:
        assert png.size == (720, 315)  # 3 x 2.4 inch columns; 2.4 + 0.3 + 0.45 inch (the timeline) at 100 dpi
        pixels = np.asarray(png.convert("RGB")).astype(int)
    # the steps' spans in their colours (alpha 0.8 on white), the first wider than the second
    first, second = np.array([0x8D, 0xD3, 0xC7]), np.array([0xFD, 0xB4, 0x62])
    on_white = lambda c: np.round(0.8 * c + 0.2 * 255)  # noqa: E731
    share = [(np.abs(pixels - on_white(c)).max(-1) <= 6).sum() for c in (first, second)]
    assert share[0] > 1.2 * share[1] > 0


def test_bad_requests_are_refused_clearly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    clip = clip_from_mmm(_walking_in_place(0.3))
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        render_animation([clip], tmp_path / "x.avi")
    with pytest.raises(ValueError, match="no motions"):
        render_animation([], tmp_path / "x.gif")
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="needs ffmpeg"):
        render_animation([clip], tmp_path / "x.mp4")


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_where_ffmpeg_exists(tmp_path: Path) -> None:
    out = render_animation([clip_from_mmm(_walking_in_place(0.5))], tmp_path / "x.mp4", fps=10)
    assert out.stat().st_size > 1000


def test_clips_face_the_camera_and_stand_in_place_without_a_root() -> None:
    standing = clip_from_mmm(_walking_in_place(0.5))
    pelvis = standing.positions[:, POINT_INDEX["pelvis"]]
    assert np.allclose(pelvis[:, :2], 0) and np.allclose(pelvis[:, 2], 0.53 * 1.75)
    # a body turned to face -x and standing at (2 m, 1 m) is turned back to face +y over the origin
    turned = forward_kinematics(np.zeros((2, 44)), KITML_JOINTS, np.array([[2000, 1000, 900.0]] * 2),
                                np.array([[0, 0, np.pi / 2]] * 2))  # fmt: skip
    faced = facing_first_frame(turned)
    assert np.allclose(faced[0, POINT_INDEX["pelvis"]], [0, 0, 0.9])
    toes = faced[0, POINT_INDEX["left_toe_tip"]] - faced[0, POINT_INDEX["left_heel"]]
    assert toes[1] > 0.1 and abs(toes[0]) < 0.05
    assert faced[0, POINT_INDEX["left_hand"], 0] < 0 < faced[0, POINT_INDEX["right_hand"], 0]


def test_m2l_render_command(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    a, b = tmp_path / "a_mmm.xml", tmp_path / "b_mmm.xml"
    write_mmm(_walking_in_place(1.2), a)
    write_mmm(_walking_in_place(0.6), b)
    assert main(["render", str(a), str(b), "--out", str(tmp_path / "ab.gif"), "--fps", "5", "--titles", "A", "B"]) == 0
    with Image.open(tmp_path / "ab.gif") as gif:
        assert gif.n_frames == 6 and gif.size == (640, 350)
    assert main(["render", str(a), "--out", str(tmp_path / "a.png"), "--strip", "3"]) == 0
    with Image.open(tmp_path / "a.png") as png:
        assert png.size == (720, 270)
    assert main(["render", str(a), "--out", str(tmp_path / "c.gif"), "--titles", "A", "B"]) == 2
    assert "2 title(s) for 1 motion(s)" in capsys.readouterr().err


def test_motion_clip_duration() -> None:
    assert MotionClip(np.zeros((25, 3, 3)), 10.0).duration == 2.5


def test_render_mixes_files_and_a_releases_motions(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    release = tmp_path / "release"
    release.mkdir()
    write_mmm(_walking_in_place(0.4), release / "00004_mmm.xml")
    write_mmm(_walking_in_place(0.4), release / "00005_mmm.xml")
    single = tmp_path / "mine.xml"
    write_mmm(_walking_in_place(0.6), single)
    out = tmp_path / "mixed.png"
    assert main(["render", str(single), str(release), "--id", "00005", "--strip", "2", "--out", str(out)]) == 0
    with Image.open(out) as png:
        assert png.size == (480, 510)  # two rows: the file and release motion 00005
    assert "2 motion(s)" in capsys.readouterr().out
