"""The root-motion block of input features (data.root_features)."""

from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.inputs import MotionInput, model_input, read_motion_file
from m2l_l2m.data.joints import KITML_JOINTS
from m2l_l2m.data.mmm import MMMMotion, read_mmm
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import (
    ROOT_FEATURES,
    MotionLayout,
    centred_rate,
    integrate_root,
    motion_columns,
    root_velocity_features,
)

FIXTURES = Path(__file__).parent.parent / "fixtures"


def _travelling(yaw: float, forward: float, left: float, yaw_rate: float = 0.0, frames: int = 201) -> MMMMotion:
    """A root moving at constant body-frame velocity (m/s) at 100 Hz, starting with heading ``yaw``."""
    t = np.arange(frames) / 100.0
    heading = yaw + yaw_rate * t
    fwd = np.stack([-np.sin(heading), np.cos(heading)], 1)
    lft = np.stack([-np.cos(heading), -np.sin(heading)], 1)
    velocity = 1000.0 * (forward * fwd + left * lft)
    xy = np.array([300.0, -200.0]) + np.concatenate([np.zeros((1, 2)), np.cumsum(velocity[:-1] / 100.0, 0)])
    position = np.column_stack([xy, np.full(frames, 950.0)])
    rotation = np.column_stack([np.zeros(frames), np.zeros(frames), heading])
    return MMMMotion(list(KITML_JOINTS), np.zeros((frames, 44), np.float32), np.arange(frames) / 100.0,
                     position, rotation)  # fmt: skip


@pytest.mark.parametrize("yaw", [0.0, 1.2, -2.5])
def test_velocity_is_measured_in_the_bodys_own_frame(yaw):
    ahead = root_velocity_features(_travelling(yaw, forward=1.5, left=0.0))
    aside = root_velocity_features(_travelling(yaw, forward=0.0, left=-0.4))
    assert ahead.shape == (201, 4) and ahead.dtype == np.float32
    np.testing.assert_allclose(ahead[10:-10, :3], [[1.5, 0.0, 0.0]] * 181, atol=1e-6)
    np.testing.assert_allclose(aside[10:-10, :3], [[0.0, -0.4, 0.0]] * 181, atol=1e-6)  # a step to the right


def test_yaw_rate_survives_the_wrap_at_pi():
    turning = _travelling(3.0, forward=0.0, left=0.0, yaw_rate=0.8)
    turning.root_rotation[:, 2] = np.angle(np.exp(1j * turning.root_rotation[:, 2]))  # wrapped to (-pi, pi]
    assert np.ptp(turning.root_rotation[:, 2]) > 6  # it does wrap
    np.testing.assert_allclose(root_velocity_features(turning)[:, 3], 0.8, atol=1e-6)


def test_centred_rate_spans_one_tenth_of_a_second_clamped_at_the_ends():
    x = np.array([0.0, 1.0, 3.0, 6.0, 10.0, 15.0, 21.0, 28.0, 36.0, 45.0, 55.0, 66.0])
    rate = centred_rate(x, 20.0)  # 0.1 s at 20 Hz: one frame either side
    assert rate[5] == pytest.approx((21.0 - 10.0) / 0.1)
    assert rate[0] == pytest.approx((1.0 - 0.0) / 0.05) and rate[-1] == pytest.approx((66.0 - 55.0) / 0.05)
    assert centred_rate(x[:1], 20.0).tolist() == [0.0]


def test_integrating_the_features_gives_back_a_circle():
    motion = _travelling(0.7, forward=1.0, left=0.2, yaw_rate=0.5, frames=1001)
    features = root_velocity_features(motion)[::10]  # 10 Hz, as a model reads and writes them
    position, rotation = integrate_root(features, 10.0, start_height_mm=900.0)
    recorded = motion.root_position[::10] - motion.root_position[0]
    # the integral starts facing +y: turn the recording's start heading away
    c, s = np.cos(-0.7), np.sin(-0.7)
    recorded_xy = recorded[:, :2] @ np.array([[c, -s], [s, c]]).T
    assert np.abs(position[:, :2] - recorded_xy).max() < 5.0  # mm, over 10 s and about 10 m
    np.testing.assert_allclose(rotation[:, 2], 0.5 * np.arange(101) / 10.0, atol=1e-5)
    np.testing.assert_allclose(position[:, 2], 900.0, atol=1e-3)
    assert rotation[:, :2].tolist() == [[0.0, 0.0]] * 101


def test_integrate_root_checks_its_columns():
    with pytest.raises(ValueError, match=r"root features must be \[T, 4\]"):
        integrate_root(np.zeros((5, 3)), 10.0)


def test_real_walk_goes_forward():
    """KIT-ML 00001 (a walk): the root travels 1.36 m, forward in the body's frame."""
    motion = read_mmm(FIXTURES / "00001_mmm.xml")
    features = root_velocity_features(motion)
    assert np.isfinite(features).all()
    walking = features[250:350]
    assert walking[:, 0].mean() > 0.5 and abs(walking[:, 1].mean()) < 0.3 * walking[:, 0].mean()
    position, _ = integrate_root(features[::10], 10.0)
    travelled = np.linalg.norm(motion.root_position[-1, :2] - motion.root_position[0, :2])
    assert np.linalg.norm(position[-1, :2]) == pytest.approx(travelled, rel=0.1)


def test_a_motion_without_a_root_trajectory_is_refused_by_name():
    motion = read_mmm(FIXTURES / "00001_mmm.xml")
    motion.root_position = None
    with pytest.raises(DataFormatError, match=r"walk\.xml: MotionFrames: has no <RootPosition>"):
        root_velocity_features(motion, source="walk.xml")
    assert motion_columns(motion, KITML_JOINTS, root=False).shape == (378, 44)  # not needed without


def test_layout_of_a_checkpoint_and_its_parts():
    old = MotionLayout.of({"joints": list(KITML_JOINTS)})  # a checkpoint from before root features
    new = MotionLayout.of({"joints": list(KITML_JOINTS), "root_features": list(ROOT_FEATURES)})
    assert (old.width, old.has_root, new.width, new.has_root) == (44, False, 48, True)
    x = np.arange(2 * 48).reshape(2, 48)
    assert new.joint_part(x).shape == (2, 44) and new.root_part(x).tolist() == x[:, 44:].tolist()
    assert old.root_part(x[:, :44]) is None and new.names[-1] == "root_yaw_rate"


def test_model_input_with_the_root_block():
    item = read_motion_file(FIXTURES / "00001_mmm.xml")
    layout = MotionLayout(tuple(KITML_JOINTS), ROOT_FEATURES)
    norm = NormStats(np.zeros(48, np.float32), np.ones(48, np.float32))
    features = model_input(item, layout, norm, 10, 0)
    assert features.shape == (38, 48)
    np.testing.assert_allclose(features[:, 44:], root_velocity_features(item.motion)[::10], atol=1e-6)
    item.motion.root_rotation = None
    with pytest.raises(DataFormatError, match=r"00001_mmm\.xml: MotionFrames: has no <RootRotation>"):
        model_input(MotionInput("00001", item.file, item.motion), layout, norm, 10, 0)
