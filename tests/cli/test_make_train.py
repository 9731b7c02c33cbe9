"""`make train`'s stages: each once, after what it reads, and a finished stage skipped on a rerun.

Read from ``make -n`` (nothing runs): the stages' command lines in the order one job would run them.
"""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


def _stages(run_dir: Path) -> list[str]:
    """The commands ``make train`` would run, one job at a time: ``train:EXPERIMENT``,
    ``eval:STAGE`` and ``compare``."""
    out = subprocess.run(["make", "-n", "train", f"RUN_DIR={run_dir}", "JOBS=1"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout  # fmt: skip
    stages = []
    for line in out.splitlines():
        if (train := re.search(r"m2l-train .*experiment=(\w+)", line)) is not None:
            stages.append(f"train:{train.group(1)}")
        elif (evaluate := re.search(r"m2l-eval .*ckpt_path=\S+/(\w+) ", line)) is not None:
            stages.append(f"eval:{evaluate.group(1)}")
        elif "m2l compare" in line:
            stages.append("compare")
    return stages


def test_every_stage_runs_once_after_what_it_reads(tmp_path: Path) -> None:
    stages = _stages(tmp_path / "run")
    trainings = ["m2l", "root_m2l", "evaluator", "tokenizer", "l2m", "l2m_tokens"]
    assert sorted(s for s in stages if s.startswith("train:")) == sorted(f"train:synthetic_{t}" for t in trainings)
    assert sorted(s for s in stages if s.startswith("eval:")) == sorted(
        f"eval:{s}" for s in ["m2l", "m2l_root", "evaluator", "tokenizer", "l2m", "l2m_tokens"]
    )
    at = {s: i for i, s in enumerate(stages)}
    assert at["train:synthetic_m2l"] < at["train:synthetic_l2m"]  # the round trip's describer
    assert at["train:synthetic_tokenizer"] < at["train:synthetic_l2m_tokens"]
    assert at["train:synthetic_root_m2l"] < at["train:synthetic_l2m_tokens"]
    assert at["train:synthetic_evaluator"] < min(at["eval:l2m"], at["eval:l2m_tokens"])  # the protocol's judge
    assert at["train:synthetic_root_m2l"] < at["eval:tokenizer"]
    assert at["compare"] > max(at["eval:l2m"], at["eval:l2m_tokens"])


def test_a_rerun_skips_the_finished_stages(tmp_path: Path) -> None:
    run = tmp_path / "run"
    (run / ".done").mkdir(parents=True)
    for stage in ("m2l", "m2l-eval", "tokenizer"):
        (run / ".done" / stage).touch()
    stages = _stages(run)
    assert "train:synthetic_m2l" not in stages and "eval:m2l" not in stages
    assert "train:synthetic_tokenizer" not in stages
    assert "eval:tokenizer" in stages and "train:synthetic_l2m" in stages


def _set_up_commands(target: str, venv: Path) -> list[str]:
    """The pip installs ``make -n TARGET`` would run into a ``venv`` that does not exist yet."""
    out = subprocess.run(["make", "-n", target, f"VENV={venv}", f"RUN_DIR={venv.parent / 'run'}", "JOBS=1"],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout  # fmt: skip
    return [line.split("pip install", 1)[1].strip() for line in out.splitlines() if "/bin/pip install" in line]


def test_train_installs_the_package_alone_and_setup_adds_the_test_tools_and_the_demo(tmp_path: Path) -> None:
    venv = tmp_path / ".venv"
    torch_pin = "torch==2.13.0"
    assert _set_up_commands("train", venv) == [torch_pin, "-e ."]
    assert _set_up_commands("setup", venv) == [torch_pin, "-e .", '-e ".[dev,demo]"']
    assert _set_up_commands("test", venv) == [torch_pin, "-e .", '-e ".[dev,demo]"']
