"""Shared fixtures: small releases built from the real MMM files, a tiny synthetic corpus, and the
smoke checkpoints of both directions, the tokenizer and the token model, each trained once per
session by the command-line tools when a test asks for it."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import BIN, REAL_MMM, write_record
from helpers import run_tool as _run


@pytest.fixture
def real_release(tmp_path: Path) -> Path:
    """A two-record release made of the real 00001 motion (a second copy as 00003)."""
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["A person walks forward.", "Someone is walking  forwards slowly"])
    write_record(folder, "00003", REAL_MMM, ["a human walks"])
    return folder


@pytest.fixture(scope="session")
def tiny_release(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The ``tiny`` synthetic preset, generated once per test session."""
    from m2l_l2m.data.synthetic import generate_release

    return generate_release("tiny", 0, tmp_path_factory.mktemp("synthetic") / "tiny")


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    if not (BIN / "m2l-train").exists():
        pytest.skip("m2l-train is not installed in this environment")
    root = tmp_path_factory.mktemp("smoke")
    out, run = root / "outputs", root / "run"
    _run("m2l-train", "experiment=smoke", "logger=[csv,wandb]", f"paths.output_root={out}", f"hydra.run.dir={run}")
    return {"root": root, "out": out, "run": run}


@pytest.fixture(scope="session")
def l2m_run(smoke_run) -> Path:
    run = smoke_run["root"] / "l2m"
    _run("m2l-train", "experiment=smoke", "task=l2m", f"roundtrip.m2l_ckpt={smoke_run['run']}/checkpoints/last.ckpt",
         f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={run}")  # fmt: skip
    return run


@pytest.fixture(scope="session")
def tokenizer_run(smoke_run) -> Path:
    run = smoke_run["root"] / "tokenizer"
    _run("m2l-train", "experiment=smoke", "task=tokenizer", "data.val_views=[annotations]", "callbacks.tsne=null",
         "callbacks.generated_motions=null", f"paths.output_root={smoke_run['out']}",
         f"hydra.run.dir={run}")  # fmt: skip
    return run


@pytest.fixture(scope="session")
def tokens_run(smoke_run, tokenizer_run) -> Path:
    run = smoke_run["root"] / "l2m_tokens"
    _run("m2l-train", "experiment=smoke", "task=l2m_tokens", f"model.tokenizer_ckpt={tokenizer_run}",
         f"roundtrip.m2l_ckpt={smoke_run['run']}", "callbacks.tsne=null", f"paths.output_root={smoke_run['out']}",
         f"hydra.run.dir={run}")  # fmt: skip
    return run
