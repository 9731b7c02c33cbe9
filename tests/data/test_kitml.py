import json
from pathlib import Path

import numpy as np
import pytest
from helpers import MMM_40_JOINTS, REAL_MMM, write_record, zip_folder

from m2l_l2m.data.errors import DataFormatError, MissingPartnerError
from m2l_l2m.data.kitml import iter_release, read_release


def test_folder_pairs_the_three_files_of_each_id(real_release: Path):
    release = read_release(real_release)
    assert [r.id for r in release.records] == ["00001", "00003"]
    first = release.records[0]
    assert first.annotations == ["A person walks forward.", "Someone is walking  forwards slowly"]
    assert first.meta["nb_annotations"] == 2
    assert first.meta["source"]["database"]["identifier"] == "kit"
    assert first.motion.joint_angles.shape == (378, 44)
    assert release.skipped == []


def test_c3d_files_are_optional_and_ignored(real_release: Path):
    (real_release / "00001_raw.c3d").write_bytes(b"not a c3d file, never read")
    assert len(read_release(real_release).records) == 2


def test_zip_and_folder_give_identical_records(real_release: Path, tmp_path: Path):
    archive = zip_folder(real_release, tmp_path / "2016-10-10.zip")
    from_folder, from_zip = read_release(real_release).records, read_release(archive).records
    assert [r.id for r in from_zip] == [r.id for r in from_folder]
    for a, b in zip(from_folder, from_zip):
        assert (a.annotations, a.meta) == (b.annotations, b.meta)
        np.testing.assert_array_equal(a.motion.joint_angles, b.motion.joint_angles)
        np.testing.assert_array_equal(a.motion.root_position, b.motion.root_position)
    assert from_zip[0].mmm_file.endswith("2016-10-10.zip!2016-10-10/00001_mmm.xml")


def _break(folder: Path, case: str) -> tuple[str, str]:
    """Damage record 00003 in one way; return (file name, expected message part)."""
    if case == "missing partner":
        (folder / "00003_meta.json").unlink()
        return "00003_meta.json", "missing partner file 00003_meta.json"
    if case == "annotations not a list":
        (folder / "00003_annotations.json").write_text('{"a": 1}')
        return "00003_annotations.json", "expected a list of strings, got dict"
    if case == "annotation not a string":
        (folder / "00003_annotations.json").write_text('["fine", 3]')
        return "00003_annotations.json", "item 1: expected a string, got int"
    if case == "nb_annotations disagrees":
        meta = json.loads((folder / "00003_meta.json").read_text())
        meta["nb_annotations"] = 5
        (folder / "00003_meta.json").write_text(json.dumps(meta))
        return "00003_meta.json", "nb_annotations: says 5 but 00003_annotations.json holds 1"
    if case == "invalid json":
        (folder / "00003_annotations.json").write_text("[oops")
        return "00003_annotations.json", "not valid JSON"
    if case == "malformed xml":
        (folder / "00003_mmm.xml").write_text("<MMM><Motion>")
        return "00003_mmm.xml", "malformed XML"
    if case == "short frame":
        text = REAL_MMM.read_text().replace("-0.612953 0.0476239 ", "-0.612953 ", 1)
        (folder / "00003_mmm.xml").write_text(text)
        return "00003_mmm.xml", "frame 0 <JointPosition>: expected 44 values, found 43"
    raise AssertionError(case)


CASES = ["missing partner", "annotations not a list", "annotation not a string", "nb_annotations disagrees",
         "invalid json", "malformed xml", "short frame"]  # fmt: skip


@pytest.mark.parametrize("case", CASES)
def test_bad_record_raises_naming_the_file_and_problem(real_release: Path, case: str):
    name, message = _break(real_release, case)
    with pytest.raises(DataFormatError, match=message) as info:
        read_release(real_release)
    assert info.value.file.endswith(name)
    assert name in str(info.value)


@pytest.mark.parametrize("case", CASES)
def test_skip_keeps_every_valid_record_and_lists_the_bad_one(real_release: Path, case: str):
    name, message = _break(real_release, case)
    release = read_release(real_release, on_error="skip")
    assert [r.id for r in release.records] == ["00001"]
    assert len(release.skipped) == 1
    assert release.skipped[0].id == "00003"
    assert release.skipped[0].file.endswith(name)
    assert message in release.skipped[0].reason


def test_missing_partner_is_its_own_error_type(real_release: Path):
    (real_release / "00001_annotations.json").unlink()
    with pytest.raises(MissingPartnerError, match="record 00001"):
        read_release(real_release)


def test_missing_release_and_bad_on_error_are_clear_errors(tmp_path: Path, real_release: Path):
    with pytest.raises(FileNotFoundError, match="KIT-ML release not found"):
        read_release(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="on_error must be 'raise' or 'skip'"):
        list(iter_release(real_release, on_error="ignore"))


def test_40_joint_motion_reads_as_a_record(tmp_path: Path):
    write_record(tmp_path / "r", "00007", MMM_40_JOINTS, ["a person waves"])
    (record,) = read_release(tmp_path / "r").records
    assert record.motion.missing_joints() == ["LFx_joint", "LMrot_joint", "RFx_joint", "RMrot_joint"]


def test_progress_is_reported_per_record(real_release: Path):
    calls = []
    list(iter_release(real_release, progress=lambda done, total: calls.append((done, total))))
    assert calls == [(1, 2), (2, 2)]
