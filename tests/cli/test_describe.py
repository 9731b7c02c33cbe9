"""``m2l describe``: an MMM file, a release folder or zip, broken input, the JSON shape."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import REAL_MMM, zip_folder

from m2l_l2m.cli.main import main

WIDTH = 3


def _describe(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str, str]:
    code = main(["describe", *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _unannotated(folder: Path, ids: list[str]) -> Path:
    folder.mkdir(parents=True)
    for motion_id in ids:
        (folder / f"{motion_id}_mmm.xml").write_bytes(REAL_MMM.read_bytes())
    return folder


def test_one_file_prints_ranked_descriptions_best_first(smoke_run, capsys):
    code, out, _ = _describe(capsys, str(smoke_run["run"]), str(REAL_MMM), "--width", str(WIDTH))
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == f"00001 ({REAL_MMM})"
    ranked = lines[1 : 1 + WIDTH]
    assert [line.split(".")[0].strip() for line in ranked] == ["1", "2", "3"]
    scores = [float(line.rsplit("log p ", 1)[1].rstrip(")")) for line in ranked]
    assert scores == sorted(scores, reverse=True) and all(s < 0 for s in scores)


def test_small_batches_by_length_give_the_same_descriptions_in_file_order(smoke_run, tmp_path: Path, capsys):
    import dataclasses

    from m2l_l2m.data.mmm import read_mmm, write_mmm

    folder = tmp_path / "release"
    folder.mkdir()
    walk = read_mmm(REAL_MMM)
    for motion_id, frames in (("00001", 300), ("00002", 1200), ("00003", 120), ("00004", 700)):
        cut = {f: getattr(walk, f)[:frames] for f in ("joint_angles", "timesteps", "root_position", "root_rotation")}
        write_mmm(dataclasses.replace(walk, **cut), folder / f"{motion_id}_mmm.xml")
    runs = [json.loads(_describe(capsys, str(smoke_run["run"]), str(folder), "--json", "--batch-size", size)[1])
            for size in ("1", "3", "128")]  # fmt: skip
    assert [r["id"] for r in runs[0]] == ["00001", "00002", "00003", "00004"]
    assert runs[0] == runs[1] == runs[2]
    assert len({json.dumps(r["descriptions"]) for r in runs[0]}) > 1  # the four motions are told apart
    code, _, err = _describe(capsys, str(smoke_run["run"]), str(folder), "--batch-size", "0")
    assert code == 2 and "--batch-size must be at least 1, got 0" in err


def test_json_for_a_folder_and_a_zip_of_unannotated_motions(smoke_run, tmp_path: Path, capsys):
    folder = _unannotated(tmp_path / "release", ["00001", "00007"])
    _, folder_json, _ = _describe(capsys, str(smoke_run["run"]), str(folder), "--json", "--width", str(WIDTH))
    results = json.loads(folder_json)
    assert [r["id"] for r in results] == ["00001", "00007"]
    assert set(results[0]) == {"id", "file", "descriptions"}
    assert results[0]["file"] == str(folder / "00001_mmm.xml")
    for r in results:
        assert len(r["descriptions"]) == WIDTH
        assert all(set(d) == {"text", "log_prob"} and d["text"] for d in r["descriptions"])
        probs = [d["log_prob"] for d in r["descriptions"]]
        assert probs == sorted(probs, reverse=True)
    # the same motion twice: the same descriptions; and the zip gives what the folder gives
    assert results[0]["descriptions"] == results[1]["descriptions"]
    archive = zip_folder(folder, tmp_path / "release.zip")
    _, zip_json, _ = _describe(capsys, str(smoke_run["run"]), str(archive), "--json", "--width", str(WIDTH))
    zipped = json.loads(zip_json)
    assert [r["descriptions"] for r in zipped] == [r["descriptions"] for r in results]
    assert zipped[0]["file"].endswith("release.zip!2016-10-10/00001_mmm.xml")
    _, one_json, _ = _describe(capsys, str(smoke_run["run"]), str(archive), "--json", "--id", "00007")
    assert [r["id"] for r in json.loads(one_json)] == ["00007"]
    code, _, err = _describe(capsys, str(smoke_run["run"]), str(archive), "--id", "00999")
    assert code == 2 and "has no motion 00999" in err


def test_a_broken_file_is_one_line_naming_it_and_skip_mode_goes_on(smoke_run, tmp_path: Path, capsys):
    broken = tmp_path / "broken_mmm.xml"
    broken.write_bytes(REAL_MMM.read_bytes()[:5000])
    code, out, err = _describe(capsys, str(smoke_run["run"]), str(broken))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and str(broken) in err and "malformed XML" in err and "Traceback" not in err
    bomb = tmp_path / "bomb.xml"
    bomb.write_text('<?xml version="1.0"?><!DOCTYPE m [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]><MMM>&b;</MMM>')
    code, _, err = _describe(capsys, str(smoke_run["run"]), str(bomb))
    assert code == 2 and "refused unsafe XML" in err
    folder = _unannotated(tmp_path / "release", ["00001", "00002"])
    (folder / "00002_mmm.xml").write_bytes(REAL_MMM.read_bytes().replace(b"JointOrder>", b"Joint0rder>"))
    code, _, err = _describe(capsys, str(smoke_run["run"]), str(folder))
    assert code == 2 and "00002_mmm.xml" in err and "JointOrder" in err
    code, out, err = _describe(capsys, str(smoke_run["run"]), str(folder), "--on-error", "skip", "--json")
    assert code == 0 and [r["id"] for r in json.loads(out)] == ["00001"]
    assert "skipped 00002" in err


def test_other_checkpoints_and_long_motions(smoke_run, l2m_run, tmp_path: Path, capsys):
    code, _, err = _describe(capsys, str(l2m_run), str(REAL_MMM))
    assert code == 2 and "motion-to-language" in err
    # a 36 s motion: longer than the 30 s the smoke model was trained on at most
    text = REAL_MMM.read_text()
    head, frames = text.split("<MotionFrames>")
    frames, tail = frames.split("</MotionFrames>")
    blocks = frames.split("</MotionFrame>")[:-1]
    long_frames = []
    for k in range(10):
        for i, block in enumerate(blocks):
            step = (k * len(blocks) + i) / 100
            start, rest = block.split("<Timestep>")
            long_frames.append(f"{start}<Timestep>{step:g}</Timestep>{rest.split('</Timestep>', 1)[1]}</MotionFrame>")
    long_file = tmp_path / "long_mmm.xml"
    long_file.write_text(head + "<MotionFrames>" + "".join(long_frames) + "</MotionFrames>" + tail)
    code, out, err = _describe(capsys, str(smoke_run["run"]), str(long_file), "--width", "2")
    assert code == 0 and out.startswith("long") and "longer than the motions the model was trained on" in err
