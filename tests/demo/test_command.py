"""``m2l demo``'s own errors: no checkpoints to show, and a missing demo extra."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from m2l_l2m.cli.demo_commands import DESCRIBER_TASKS, default_runs, measured_judge, newest_make_train_run
from m2l_l2m.cli.main import main


def test_without_checkpoints_it_says_how_to_make_some(tmp_path: Path, monkeypatch, capsys):
    pytest.importorskip("gradio", reason="the demo extra (gradio) is not installed")
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 2
    err = capsys.readouterr().err
    assert "no checkpoints" in err and "make train" in err and "--m2l" in err


def test_a_missing_gradio_is_one_line_naming_the_install_command(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "gradio", None)  # import gradio raises ImportError
    assert main(["demo", "--m2l", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == 'm2l: error: the demo needs Gradio: pip install "m2l_l2m[demo]" (or `make setup`)'


def test_the_newest_make_train_run_with_a_last_checkpoint_is_the_default(tmp_path: Path):
    for stamp, has_checkpoint in (("2026-01-01_00-00-00", True), ("2026-02-01_00-00-00", True),
                                  ("2026-03-01_00-00-00", False)):  # fmt: skip
        run = tmp_path / stamp / "m2l"
        (run / "checkpoints").mkdir(parents=True)
        if has_checkpoint:
            (run / "checkpoints" / "last.ckpt").write_bytes(b"")
    assert newest_make_train_run("m2l", tmp_path) == tmp_path / "2026-02-01_00-00-00" / "m2l"
    assert newest_make_train_run("l2m", tmp_path) is None


def _make_run(root: Path, stamp: str, task: str, judge: float | None = None) -> Path:
    run = root / stamp / task
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "last.ckpt").write_bytes(b"")
    if judge is not None:
        (run / "eval").mkdir()
        results = {"kind_fidelity": {"train": {"rank1": 0.9}, "test": {"rank1": judge}}}
        (run / "eval" / "results.json").write_text(json.dumps(results))
    return run


def test_the_default_describer_is_the_root_block_one_where_make_train_made_one(tmp_path: Path):
    paper = _make_run(tmp_path, "2026-01-01_00-00-00", "m2l")
    assert default_runs(DESCRIBER_TASKS, tmp_path) == [paper]
    root = _make_run(tmp_path, "2026-01-01_00-00-00", "m2l_root")
    assert default_runs(DESCRIBER_TASKS, tmp_path) == [root, paper]


def test_the_measured_judge_is_read_from_the_test_split_of_the_runs_evaluation(tmp_path: Path):
    tokens = _make_run(tmp_path, "2026-01-01_00-00-00", "l2m_tokens", judge=0.737)
    mixture = _make_run(tmp_path, "2026-01-01_00-00-00", "l2m", judge=0.3)
    assert measured_judge(tokens) == 0.737 and measured_judge(mixture) == 0.3
    assert measured_judge(tokens / "checkpoints" / "last.ckpt") == 0.737
    assert measured_judge(_make_run(tmp_path, "2026-01-01_00-00-00", "m2l")) is None
    (mixture / "eval" / "results.json").write_text("{not json")
    assert measured_judge(mixture) is None
