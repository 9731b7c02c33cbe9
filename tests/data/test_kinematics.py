"""Forward kinematics of the MMM model: proportions, which points a joint moves, sides, the real fixture."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.joints import KITML_JOINTS, KITML_JOINTS_SHORT
from m2l_l2m.data.kinematics import DEFAULT_HEIGHT_M, FOOT_POINTS, POINT_INDEX, POINT_NAMES, forward_kinematics
from m2l_l2m.data.mmm import read_mmm

FIXTURE = Path(__file__).parents[1] / "fixtures" / "00001_mmm.xml"


def _pose(frames: int = 1, **angles: float) -> np.ndarray:
    q = np.zeros((frames, len(KITML_JOINTS)))
    for name, value in angles.items():
        q[:, KITML_JOINTS_SHORT.index(name)] = value
    return q


@pytest.mark.parametrize("height", [1.55, 1.75, 1.95])
def test_zero_pose_is_an_upright_figure_of_the_subjects_height(height: float) -> None:
    p = forward_kinematics(_pose(), KITML_JOINTS, height=height)[0]
    head = p[POINT_INDEX["head_top"]]
    assert abs(head[2] - height) <= 0.05 * height
    assert abs(p[list(FOOT_POINTS), 2].min()) < 0.01  # standing on the floor
    assert np.allclose(p[POINT_INDEX["pelvis"]], [0, 0, 0.53 * height])
    # upright: head above pelvis above the ankles, all on one vertical
    assert head[:2] == pytest.approx([0, 0], abs=1e-9)
    assert p[POINT_INDEX["left_ankle"], 2] < p[POINT_INDEX["left_knee"], 2] < p[POINT_INDEX["pelvis"], 2]
    assert p[POINT_INDEX["left_hand"], 2] < p[POINT_INDEX["left_shoulder"], 2]


def test_height_defaults_and_bad_input() -> None:
    p = forward_kinematics(_pose(), KITML_JOINTS)[0]
    assert p[POINT_INDEX["head_top"], 2] == pytest.approx(DEFAULT_HEIGHT_M, rel=0.05)
    with pytest.raises(ValueError, match=r"\[T, 44\]"):
        forward_kinematics(np.zeros((3, 40)), KITML_JOINTS)
    with pytest.raises(ValueError, match="height"):
        forward_kinematics(_pose(), KITML_JOINTS, height=-1.0)


def test_flexing_a_knee_moves_only_that_legs_shank_and_foot() -> None:
    rest = forward_kinematics(_pose(), KITML_JOINTS)[0]
    bent = forward_kinematics(_pose(LKx=-1.2), KITML_JOINTS)[0]
    moved = {POINT_NAMES[i] for i in np.flatnonzero(np.abs(bent - rest).max(1) > 1e-9)}
    assert moved == {"left_ankle", "left_heel", "left_midfoot", "left_toe", "left_toe_tip"}
    ankle = bent[POINT_INDEX["left_ankle"]] - bent[POINT_INDEX["left_knee"]]
    assert ankle[1] < -0.3  # flexion (negative LKx) swings the shank backwards (-y)
    assert np.linalg.norm(ankle) == pytest.approx(0.246 * DEFAULT_HEIGHT_M)


def test_left_is_on_the_figures_left() -> None:
    # body facing +y: its left is -x; turned by yaw 90 degrees it faces -x and its left is -y
    p = forward_kinematics(_pose(), KITML_JOINTS)[0]
    assert p[POINT_INDEX["left_hand"], 0] < 0 < p[POINT_INDEX["right_hand"], 0]
    turned = forward_kinematics(_pose(), KITML_JOINTS, np.array([[0, 0, 900.0]]), np.array([[0, 0, np.pi / 2]]))[0]
    assert turned[POINT_INDEX["left_hand"], 1] < -0.1 and turned[POINT_INDEX["right_hand"], 1] > 0.1
    assert turned[POINT_INDEX["left_toe_tip"], 0] < -0.1  # the feet point forward, to -x


def test_real_fixture_walks_facing_forward_with_its_feet_on_the_floor() -> None:
    m = read_mmm(FIXTURE)
    p = forward_kinematics(m.select_joints(), KITML_JOINTS, m.root_position, m.root_rotation, m.height)
    lowest = p[:, list(FOOT_POINTS), 2].min(1)
    assert lowest.min() > -0.05 and lowest.max() - lowest.min() < 0.10
    head = p[:, POINT_INDEX["head_top"], 2]
    assert np.all(np.abs(head - m.height) < 0.05 * m.height)
    # the subject walks: left is up x travel, and the left hip is on that side in every frame
    travel = p[-1, POINT_INDEX["pelvis"], :2] - p[0, POINT_INDEX["pelvis"], :2]
    assert np.linalg.norm(travel) > 1.0
    left = np.array([-travel[1], travel[0]]) / np.linalg.norm(travel)
    across = p[:, POINT_INDEX["left_hip"], :2] - p[:, POINT_INDEX["right_hip"], :2]
    assert np.all(across @ left > 0.1)
    # and the toes point where it goes
    toes = p[:, POINT_INDEX["left_toe_tip"], :2] - p[:, POINT_INDEX["left_heel"], :2]
    assert np.mean(toes @ travel > 0) > 0.9


def _mirrored_angles(q: np.ndarray, names: list[str]) -> np.ndarray:
    """The joint angles of the mirror image, by the package's rule (:func:`m2l_l2m.data.mirror.mirror_columns`)."""
    from m2l_l2m.data.mirror import mirror_columns

    source, sign = mirror_columns(names)
    return q[:, source] * sign


def test_the_mirrored_angles_give_the_mirror_image_of_the_real_walk() -> None:
    """The MMM model's two sides mirror each other: swapping sides and negating the y and z rotations
    mirrors every point of the real 00001 walk (the feet within 3 mm: their markers are not placed
    symmetrically), and the recording rests with the shoulders' Sy of opposite signs."""
    motion = read_mmm(FIXTURE)
    q = np.asarray(motion.joint_angles, dtype=np.float64)
    points = forward_kinematics(q, motion.joint_names)
    mirrored = forward_kinematics(_mirrored_angles(q, motion.joint_names), motion.joint_names)
    other_side = [n.replace("left", "@").replace("right", "left").replace("@", "right") for n in POINT_NAMES]
    swap = [POINT_NAMES.index(n) for n in other_side]
    expected = points[:, swap] * np.array([-1.0, 1.0, 1.0])
    error = np.linalg.norm(mirrored - expected, axis=-1).max(axis=0)  # per point, metres
    feet = [POINT_INDEX[n] for n in POINT_NAMES if any(k in n for k in ("midfoot", "toe"))]
    assert error[feet].max() < 0.003
    assert np.delete(error, feet).max() < 1e-9
    short = [n.removesuffix("_joint") for n in motion.joint_names]
    assert q[:, short.index("LSy")].mean() > 0 > q[:, short.index("RSy")].mean()


@pytest.mark.xfail(strict=True, reason="known: the synthetic generator gives both shoulders' Sy the same sign "
                   "(docs/data.md 'The synthetic corpus'); fixing it is a generator version 4")  # fmt: skip
def test_the_synthetic_rest_pose_is_mirror_symmetric() -> None:
    from m2l_l2m.data.synthetic.animate import REST_POSE

    q = np.array([[REST_POSE.get(n, 0.0) for n in KITML_JOINTS_SHORT]])
    assert np.allclose(_mirrored_angles(q, list(KITML_JOINTS)), q)
