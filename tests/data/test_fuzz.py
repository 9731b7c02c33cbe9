"""Property-based fuzzing of the readers over mutations of the real 00001 record (hypothesis): a
reader returns a valid record or raises DataFormatError naming one of the record's files, never
anything else; skip mode accounts for every record. Plus the odd inputs a fuzzer rarely finds: deep nesting, huge files,
zip members with unsafe or duplicate names, a zip bomb, a folder named like a record."""

from __future__ import annotations

import json
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from helpers import REAL_MMM, write_record, zip_folder
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from m2l_l2m.data import kitml
from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.kitml import SkippedRecord, iter_release, read_release

MMM = REAL_MMM.read_bytes()
ANNOTATIONS = json.dumps(["A person walks forward.", "Someone is walking"]).encode()
PARTS = ("_mmm.xml", "_annotations.json", "_meta.json")
# derandomized: the same 120 examples in every run, so CI never fails by the luck of the draw; raise
# max_examples (e.g. 2000) for a wider search when changing the readers
FUZZ = settings(max_examples=120, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])  # fmt: skip


def _mutate(data: bytes, kind: str, position: float, value: int, junk: bytes) -> bytes:
    at = int(position * len(data))
    if kind == "truncate":
        return data[:at]
    if kind == "flip":
        return data[:at] + bytes([data[at % len(data)] ^ (value or 1)]) + data[at + 1 :] if data else data
    if kind == "insert":
        return data[:at] + junk + data[at:]
    if kind == "delete":
        return data[:at] + data[at + 1 + value % 64 :]
    if kind == "duplicate":  # a stretch written twice (duplicated frames, tags)
        return data[:at] + data[at : at + 50 + value * 8] + data[at:]
    if kind == "number":  # a value replaced by something that is not a finite number
        text = data.decode("utf-8", "replace")
        marker = text.find("<JointPosition>", at)
        if marker < 0:
            return data
        start = marker + len("<JointPosition>")
        replacement = ["nan", "inf", "-inf", "", "1e999", "0x1", "١", "1,5"][value % 8]
        end = text.find(" ", start)
        return (text[:start] + replacement + text[end:]).encode()
    raise AssertionError(kind)


mutations = st.tuples(
    st.sampled_from(PARTS),
    st.sampled_from(["truncate", "flip", "insert", "delete", "duplicate", "number"]),
    st.floats(0, 1, allow_nan=False),
    st.integers(0, 255),
    st.binary(min_size=1, max_size=40),
)


def _release(folder: Path, mutated_part: str, mutated: bytes) -> Path:
    write_record(folder, "00001", REAL_MMM, ["A person walks forward.", "Someone is walking"])
    write_record(folder, "00002", REAL_MMM, ["a human walks"])
    (folder / f"00001{mutated_part}").write_bytes(mutated)
    return folder


def _valid(record: kitml.Record) -> bool:
    m = record.motion
    return (m.joint_angles.ndim == 2 and m.joint_angles.shape[0] == len(m.timesteps) > 0
            and bool(np.all(np.isfinite(m.joint_angles))) and bool(np.all(np.diff(m.timesteps) > 0))
            and all(isinstance(a, str) for a in record.annotations))  # fmt: skip


@pytest.mark.slow
@FUZZ
@given(mutations, st.booleans())
def test_a_mutated_record_is_read_validly_or_refused_naming_its_file(mutation, as_zip: bool) -> None:
    part, kind, position, value, junk = mutation
    original = {"_mmm.xml": MMM, "_annotations.json": ANNOTATIONS}.get(part)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "release"
        write_record(folder, "00001", REAL_MMM, ["x"])  # for the meta bytes
        original = original if original is not None else (folder / "00001_meta.json").read_bytes()
        source = _release(folder, part, _mutate(original, kind, position, value, junk))
        if as_zip:
            source = zip_folder(folder, Path(tmp) / "release.zip")
        try:
            records = read_release(source).records
        except DataFormatError as err:
            # the mutated file, or its partner when the two disagree (annotations cut to one of two
            # strings no longer match the meta file's nb_annotations)
            assert any(f"00001{p}" in err.file for p in PARTS) and str(err).startswith(err.file)
        else:
            assert [r.id for r in records] == ["00001", "00002"] and all(_valid(r) for r in records)
        skipped: list[SkippedRecord] = []
        kept = [r.id for r in iter_release(source, on_error="skip", skipped=skipped)]
        assert sorted(kept + [s.id for s in skipped]) == ["00001", "00002"]  # every record accounted for
        assert "00002" in kept


def _one_bad_file(tmp_path: Path, name: str, data: bytes) -> Path:
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["a person walks"])
    (folder / name).write_bytes(data)
    return folder


@pytest.mark.parametrize("name, data, reason", [
    ("00001_annotations.json", b"[" * 5000 + b"]" * 5000, "nested too deeply"),
    ("00001_meta.json", b"{\"a\":" * 100000 + b"1" + b"}" * 100000, "nested too deeply"),
    ("00001_annotations.json", b"\xff\xfe[\x00]\x00", "not valid JSON"),
    ("00001_mmm.xml", b"<?xml version='1.0' encoding='klingon'?><MMM/>", "malformed XML"),
    ("00001_mmm.xml", "<?xml version='1.0' encoding='utf-16'?><MMM/>".encode("utf-32"), "malformed XML"),
    ("00001_mmm.xml", b"<MMM>" + b"<a>" * 100000 + b"</a>" * 100000 + b"</MMM>", "no <Motion>"),
])  # fmt: skip
def test_odd_files_are_refused_as_data_errors(tmp_path: Path, name: str, data: bytes, reason: str) -> None:
    folder = _one_bad_file(tmp_path, name, data)
    with pytest.raises(DataFormatError, match=reason) as err:
        read_release(folder)
    assert err.value.file.endswith(name)
    skipped: list[SkippedRecord] = []
    assert list(iter_release(folder, on_error="skip", skipped=skipped)) == [] and len(skipped) == 1


def test_size_limits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(kitml.MAX_FILE_BYTES, "json", 1000)
    folder = _one_bad_file(tmp_path, "00001_annotations.json", json.dumps(["a" * 5000]).encode())
    with pytest.raises(DataFormatError, match="larger than the 0 MiB limit"):
        read_release(folder)
    archive = zip_folder(folder, tmp_path / "big.zip")
    with pytest.raises(DataFormatError, match="over the 0 MiB limit"):
        read_release(archive)


def test_zip_oddities(tmp_path: Path) -> None:
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["a person walks"])
    write_record(folder, "00002", REAL_MMM, ["a person walks"])
    write_record(folder, "00003", REAL_MMM, ["a person walks"])
    archive = tmp_path / "odd.zip"
    with zipfile.ZipFile(archive, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for p in sorted(folder.iterdir()):
            if p.name.startswith("00001_mmm"):  # would leave an extraction folder
                z.writestr(zipfile.ZipInfo(f"../../{p.name}"), p.read_bytes())
            elif p.name.startswith("00002_mmm"):  # ZipInfo keeps the leading slash (z.write drops it)
                z.writestr(zipfile.ZipInfo(f"/abs/{p.name}"), p.read_bytes())
            else:
                z.write(p, f"top/{p.name}")
        z.write(folder / "00003_meta.json", "top/again/00003_meta.json")  # a duplicate base name
        z.writestr("top/00009_mmm.xml/", b"")  # a directory named like a record's motion file
        z.writestr("top/00009_annotations.json", b"[]")
        z.writestr("top/00009_meta.json", b"{}")
        z.writestr("top/00004_mmm.xml", b"0" * (20 * 2**20))  # a small bomb: 20 MiB of zeros
        z.writestr("top/00004_annotations.json", b"[]")
        z.writestr("top/00004_meta.json", b"{}")
    skipped: list[SkippedRecord] = []
    assert list(iter_release(archive, on_error="skip", skipped=skipped)) == []
    reasons = {s.id: s.reason for s in skipped}
    assert set(reasons) == {"00001", "00002", "00003", "00004", "00009"}
    assert "unsafe member name '../../00001_mmm.xml'" in reasons["00001"]
    assert "unsafe member name '/abs/00002_mmm.xml'" in reasons["00002"]
    assert "two members named 00003_meta.json" in reasons["00003"]
    assert "malformed XML" in reasons["00004"]  # inflated only up to the limit, then parsed and refused
    assert "missing partner file" in reasons["00009"]


def test_a_damaged_zip_is_a_data_error(tmp_path: Path) -> None:
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["a person walks"])
    archive = zip_folder(folder, tmp_path / "r.zip")  # stored, not deflated
    data = bytearray(archive.read_bytes())
    middle = data.find(b"<MotionFrames>")
    data[middle : middle + 16] = b"<MotionFramez>  "  # still XML, but the member's CRC-32 no longer matches
    archive.write_bytes(bytes(data))
    skipped: list[SkippedRecord] = []
    list(iter_release(archive, on_error="skip", skipped=skipped))
    assert [s.id for s in skipped] == ["00001"]
    assert "cannot be read (BadZipFile: Bad CRC-32" in skipped[0].reason
