from pathlib import Path

import numpy as np
import pytest
from helpers import MMM_40_JOINTS, REAL_MMM

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.joints import KITML_JOINTS, KITML_JOINTS_SHORT
from m2l_l2m.data.mmm import format_mmm, parse_mmm, read_mmm, write_mmm


def test_real_kitml_file_reads_with_documented_values():
    m = read_mmm(REAL_MMM)
    assert m.joint_names == list(KITML_JOINTS)
    assert m.joint_angles.shape == (378, 44)
    assert m.joint_angles.dtype == np.float32
    assert m.timesteps[-1] == pytest.approx(3.77)
    assert m.joint_angles[0, 0] == pytest.approx(-0.612953)
    assert m.root_position[0].tolist() == pytest.approx([1142.97, -252.854, 973.526])
    assert m.root_rotation[0].tolist() == pytest.approx([-0.0735726, -0.0238353, 1.64312])
    assert (m.height, m.mass, m.name) == (1.82, 100.0, "subject_id_4")
    assert m.frame_rate == pytest.approx(100.0)
    assert m.duration == pytest.approx(3.78)
    assert m.missing_joints() == []


def test_joints_are_indexed_by_name_not_position():
    m = read_mmm(REAL_MMM)
    assert m.joint_index("LKx") == KITML_JOINTS_SHORT.index("LKx") == m.joint_index("LKx_joint")
    reordered = m.select_joints(["RKx_joint", "BLNx_joint"])
    assert reordered.shape == (378, 2)
    assert reordered[0, 1] == pytest.approx(-0.612953)


def test_40_joint_variant_reports_its_missing_joints():
    m = read_mmm(MMM_40_JOINTS)
    assert m.joint_angles.shape == (265, 40)
    assert m.missing_joints() == ["LFx_joint", "LMrot_joint", "RFx_joint", "RMrot_joint"]
    with pytest.raises(KeyError, match="LFx_joint, LMrot_joint, RFx_joint, RMrot_joint"):
        m.select_joints()


@pytest.mark.parametrize("source", [REAL_MMM, MMM_40_JOINTS])
def test_writer_round_trip_gives_the_same_values(source: Path, tmp_path: Path):
    m = read_mmm(source)
    write_mmm(m, tmp_path / "out.xml")
    back = read_mmm(tmp_path / "out.xml")
    assert back.joint_names == m.joint_names
    np.testing.assert_array_equal(back.joint_angles, m.joint_angles)
    np.testing.assert_array_equal(back.timesteps, m.timesteps)
    np.testing.assert_array_equal(back.root_position, m.root_position)
    np.testing.assert_array_equal(back.root_rotation, m.root_rotation)
    assert (back.height, back.mass, back.name) == (m.height, m.mass, m.name)


FRAME = "<MotionFrame><Timestep>{t}</Timestep><JointPosition>{values}</JointPosition></MotionFrame>"


def _mmm(frames: str, order: str = "<JointOrder><Joint name='a_joint'/><Joint name='b_joint'/></JointOrder>") -> str:
    return f"<MMM><Motion name='s'>{order}<MotionFrames>{frames}</MotionFrames></Motion></MMM>"


@pytest.mark.parametrize(
    ("text", "where", "problem"),
    [
        ("<MMM><Motion>", "", "malformed XML"),
        ("<MMM></MMM>", "", "no <Motion>"),
        ("<MMM><Motion><MotionFrames/></Motion></MMM>", "Motion", "no <JointOrder>"),
        (_mmm(FRAME.format(t=0, values="1 2") + FRAME.format(t=0.01, values="1 2 3")), "frame 1 <JointPosition>",
         "expected 2 values, found 3"),
        (_mmm(FRAME.format(t=0, values="1 x")), "frame 0 <JointPosition> value 1", "not a number: 'x'"),
        (_mmm(FRAME.format(t=0, values="1 2") + FRAME.format(t=0.01, values="nan 2")),
         "frame 1 <JointPosition> value 0", "not finite"),
        (_mmm("".join(FRAME.format(t=t, values="1 2") for t in (0, 0.02, 0.01))),
         "frame 2", "timesteps must increase"),
        (_mmm(""), "MotionFrames", "no frames"),
    ],
)  # fmt: skip
def test_bad_input_raises_an_error_naming_file_place_and_problem(text: str, where: str, problem: str):
    with pytest.raises(DataFormatError, match=problem) as info:
        parse_mmm(text, source="bad_mmm.xml")
    assert info.value.file == "bad_mmm.xml"
    assert info.value.where == where
    assert str(info.value).startswith("bad_mmm.xml")


def test_entity_expansion_is_refused():
    bomb = '<?xml version="1.0"?><!DOCTYPE m [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;">]><MMM>&b;</MMM>'
    with pytest.raises(DataFormatError, match="refused unsafe XML"):
        parse_mmm(bomb, source="bomb.xml")


def test_file_with_several_motions_reads_the_first():
    first = (
        "<Motion name='subject'><JointOrder><Joint name='a_joint'/></JointOrder><MotionFrames>"
        + FRAME.format(t=0, values="0.5")
        + "</MotionFrames></Motion>"
    )
    second = first.replace("subject", "object").replace("0.5", "9")
    m = parse_mmm(f"<MMM>{first}{second}</MMM>")
    assert m.name == "subject"
    assert m.joint_angles.tolist() == [[0.5]]
    assert m.root_position is None


def test_format_with_six_digits_matches_the_release_style():
    m = read_mmm(REAL_MMM)
    text = format_mmm(m, significant_digits=6)
    assert "<JointPosition>-0.612953 0.0476239 " in text
    assert "<RootPosition>1142.97 -252.854 973.526</RootPosition>" in text
