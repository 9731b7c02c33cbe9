"""Mirror images for mirror augmentation: the column rule, z-scored mirroring, the doubled training set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from m2l_l2m.data.joints import KITML_JOINTS
from m2l_l2m.data.mirror import NormalisedMirror, mirror_columns, mirror_tokens
from m2l_l2m.data.mmm import read_mmm
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import ROOT_FEATURES

REAL_MMM = Path(__file__).parents[1] / "fixtures" / "00001_mmm.xml"
COLUMNS = [*KITML_JOINTS, *ROOT_FEATURES]


def test_the_column_rule_swaps_sides_and_negates_y_z_and_the_leftward_motions():
    source, sign = mirror_columns(COLUMNS)
    names = [c.removesuffix("_joint") for c in COLUMNS]
    rule = {names[j]: (names[source[j]], float(sign[j])) for j in range(len(names))}
    assert rule["LSy"] == ("RSy", -1.0) and rule["RSx"] == ("LSx", 1.0) and rule["LEz"] == ("REz", -1.0)
    assert rule["LMrot"] == ("RMrot", -1.0) and rule["LKx"] == ("RKx", 1.0)
    assert rule["BPx"] == ("BPx", 1.0) and rule["BTz"] == ("BTz", -1.0) and rule["BLNy"] == ("BLNy", -1.0)
    assert rule["root_forward_velocity"] == ("root_forward_velocity", 1.0)
    assert rule["root_left_velocity"] == ("root_left_velocity", -1.0)
    assert rule["root_yaw_rate"] == ("root_yaw_rate", -1.0)
    with pytest.raises(ValueError, match="cannot mirror column 'LSy_joint': its other side 'RSy' is not a column"):
        mirror_columns(["LSy_joint", "BPx_joint"])


def test_z_scored_mirroring_is_mirroring_then_z_scoring():
    raw = np.asarray(read_mmm(REAL_MMM).joint_angles, dtype=np.float32)  # [T, 44], the real 00001 walk
    norm = NormStats.fit([raw[:400], raw[400:] * 0.5 + 0.1])  # statistics that differ between sides
    mirror = NormalisedMirror.of(KITML_JOINTS, norm)
    source, sign = mirror_columns(KITML_JOINTS)
    expected = norm.normalize(raw[:, source] * sign)
    got = mirror(torch.as_tensor(norm.normalize(raw)))
    np.testing.assert_allclose(got.numpy(), expected, atol=1e-4)
    z = torch.as_tensor(norm.normalize(raw))
    np.testing.assert_allclose(mirror(mirror(z)).numpy(), z.numpy(), atol=1e-4)  # twice: the original
    with pytest.raises(ValueError, match="48 columns for statistics of 44"):
        NormalisedMirror.of(COLUMNS, norm)


def test_sentences_swap_left_and_right_only():
    assert mirror_tokens(["a", "man", "turns", "to", "the", "left", "then", "walks", "backward", "right"]) == (
        ["a", "man", "turns", "to", "the", "right", "then", "walks", "backward", "left"]
    )


def test_the_training_set_gains_each_annotations_mirror_image(tiny_release: Path, tmp_path: Path):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule

    def module(mirror: bool) -> MotionLanguageDataModule:
        dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=str(tmp_path / "cache"),
                                      train_offsets=[0, 5], root_features=True, mirror_augment=mirror)  # fmt: skip
        dm.setup()
        return dm

    plain, mirrored = module(False), module(True)
    train, doubled = plain.dataset("train", "train"), mirrored.dataset("train", "train")
    n = len(train)
    assert len(doubled) == 2 * n and len(mirrored.dataset("val", "annotations")) == len(plain.dataset("val"))
    flip = NormalisedMirror.of(mirrored.layout.names, mirrored.norm)
    named = [i for i in range(n) if "left" in train[i].text.split()]
    assert named, "the tiny corpus has sentences that say left"
    for i in (0, named[0]):
        a, b = doubled[i], doubled[i + n]
        assert a.text == train[i].text and b.text == " ".join(mirror_tokens(a.text.split()))
        assert b.words == mirrored.vocab.encode(b.text.split()) and b.motion_id == a.motion_id
        torch.testing.assert_close(b.motion, flip(a.motion))  # down-sampling and mirroring commute
    assert "right" in doubled[named[0] + n].text.split()
    assert mirrored.layout.names[-4:] == ROOT_FEATURES and mirrored.layout.width == mirrored.num_joints
