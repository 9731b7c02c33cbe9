"""Opening a checkpoint never runs code: a pickle payload is refused and never executed."""

import os
from pathlib import Path

import pytest
import torch
from helpers import REAL_MMM, run_tool

from m2l_l2m.checkpoints import (
    CheckpointError,
    SafeCheckpointIO,
    load_plain_checkpoint,
    read_checkpoint_info,
)
from m2l_l2m.lit.l2m_module import load_roundtrip_describer
from m2l_l2m.lit.loading import load_module


class _Payload:
    """Unpickling this runs ``touch marker`` (what a hostile shared checkpoint would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):  # noqa: ANN204
        return os.system, (f"touch {self.marker}",)


@pytest.fixture
def hostile(tmp_path: Path) -> tuple[Path, Path]:
    marker = tmp_path / "payload_ran"
    path = tmp_path / "hostile.ckpt"
    torch.save({"m2l_l2m": {"task": "m2l"}, "state_dict": {}, "extra": _Payload(marker)}, path)
    return path, marker


def test_the_loaders_refuse_a_payload_without_running_it(hostile):
    path, marker = hostile
    for load in (load_plain_checkpoint, read_checkpoint_info, load_roundtrip_describer, load_module,
                 SafeCheckpointIO().load_checkpoint):  # fmt: skip
        with pytest.raises(CheckpointError, match="is not a plain checkpoint of this project"):
            load(path)
    assert not marker.exists()


def test_the_commands_refuse_a_payload_without_running_it(hostile, smoke_run, tmp_path: Path):
    path, marker = hostile
    result = run_tool("m2l-eval", f"ckpt_path={path}", f"hydra.run.dir={tmp_path}/eval", check=False)
    assert result.returncode != 0 and "not a plain checkpoint" in result.stderr
    generated = run_tool("m2l", "generate", str(path), "a person walks", check=False)
    assert generated.returncode != 0 and "not a plain checkpoint" in generated.stderr
    described = run_tool("m2l", "describe", str(path), str(REAL_MMM), check=False)
    assert described.returncode == 2 and "not a plain checkpoint" in described.stderr
    # resuming through Lightning reads the checkpoint through the same loader (the smoke run's output
    # root: its tiny corpus is generated already)
    out = f"paths.output_root={smoke_run['out']}"
    resumed = run_tool("m2l-train", "experiment=smoke", "logger=none", f"ckpt_path={path}", out,
                       f"hydra.run.dir={tmp_path}/train", check=False)  # fmt: skip
    assert resumed.returncode != 0 and "not a plain checkpoint" in resumed.stderr + resumed.stdout
    assert not marker.exists()


def test_checkpoints_are_written_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    io, path = SafeCheckpointIO(), tmp_path / "checkpoints" / "last.ckpt"
    io.save_checkpoint({"epoch": 1, "w": torch.ones(3)}, path)
    assert io.load_checkpoint(path)["epoch"] == 1

    def killed_while_writing(obj, f):  # noqa: ANN001
        f.write(b"half a checkpoint")
        raise KeyboardInterrupt

    monkeypatch.setattr(torch, "save", killed_while_writing)
    with pytest.raises(KeyboardInterrupt):
        io.save_checkpoint({"epoch": 2, "w": torch.zeros(3)}, path)
    monkeypatch.undo()
    assert io.load_checkpoint(path)["epoch"] == 1  # the previous checkpoint is whole
    assert [p.name for p in path.parent.iterdir()] == ["last.ckpt"]


def test_plain_checkpoints_still_load(tmp_path: Path):
    torch.save({"m2l_l2m": {"task": "l2m", "vocab_size": 3}, "state_dict": {"w": torch.ones(2)}}, tmp_path / "ok.ckpt")
    assert read_checkpoint_info(tmp_path / "ok.ckpt") == {"task": "l2m", "vocab_size": 3}
    torch.save([1, 2], tmp_path / "list.ckpt")
    with pytest.raises(CheckpointError, match="not a dictionary"):
        load_plain_checkpoint(tmp_path / "list.ckpt")
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read checkpoint"):
        load_plain_checkpoint(tmp_path / "junk.ckpt")


def test_load_module_names_the_directions_it_takes(tmp_path: Path):
    with pytest.raises(ValueError, match="task must be one of m2l, l2m, tokenizer, evaluator .*got 'l2m_tokens'"):
        load_module(tmp_path / "none.ckpt", "l2m_tokens")  # a checkpoint task, not a direction
