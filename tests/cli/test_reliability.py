"""Reliability of m2l-train: a run killed with SIGKILL after its first checkpoint, resumed with
ckpt_path=last, ends with the same metrics as the same run uninterrupted (both directions); two runs
started together on a fresh output root share one corpus and cache; config mistakes get one line."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest
import torch
from helpers import SMALL_NET, start_tool
from helpers import run_tool as _run

# resumption is the subject, not the pictures (they leave the random stream alone, so nothing else changes)
# nor the model's size: the small network (2.0-2.5 s from the first checkpoint to the end of a run,
# against 2.5-2.8 s at smoke size, so a kill after the first checkpoint still lands well before the end)
SETTINGS = ["experiment=smoke", "trainer.max_epochs=3", "trainer.limit_train_batches=4", "trainer.limit_val_batches=2",
            "logger=none", "callbacks.generated_motions=null", "callbacks.tsne=null",
            *(o for o in SMALL_NET if o.startswith("model."))]  # fmt: skip


def _metrics(run: Path) -> dict[str, float]:
    return json.loads((run / "metrics.json").read_text())["metrics"]


@pytest.fixture(scope="module")
def shared(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One output root for the module's runs (the tiny corpus is generated once), and the
    uninterrupted reference run of each task, trained when first asked for."""
    return {"root": tmp_path_factory.mktemp("reliability"), "whole": {}}


def _uninterrupted(shared: dict, task: str) -> Path:
    if task not in shared["whole"]:
        run = shared["root"] / f"whole_{task}"
        _run("m2l-train", *SETTINGS, f"task={task}", f"paths.output_root={shared['root'] / 'out'}",
             f"hydra.run.dir={run}")  # fmt: skip
        shared["whole"][task] = run
    return shared["whole"][task]


# the kills are slow but the describer's SIGTERM, which covers the resumption in the default suite
KILLS = [pytest.param("m2l", signal.SIGKILL, marks=pytest.mark.slow),
         pytest.param("l2m", signal.SIGKILL, marks=pytest.mark.slow), ("m2l", signal.SIGTERM)]  # fmt: skip


@pytest.mark.parametrize("task, kill", KILLS)
def test_killed_run_resumes_to_the_uninterrupted_result(task: str, kill: signal.Signals, shared: dict,
                                                        tmp_path: Path) -> None:  # fmt: skip
    common = [*SETTINGS, f"task={task}", f"paths.output_root={shared['root'] / 'out'}"]
    killed = tmp_path / "killed"
    process = start_tool("m2l-train", *common, f"hydra.run.dir={killed}")
    last = killed / "checkpoints" / "last.ckpt"
    deadline = time.monotonic() + 120
    while not last.is_file() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(kill)
    _, stderr = process.communicate()
    assert last.is_file() and not (killed / "metrics.json").is_file(), "killed before the end"
    if kill == signal.SIGTERM:  # Lightning stops cleanly; the run says so and does not exit 0
        assert process.returncode == 143 and "stopped by SIGTERM" in stderr and "ckpt_path=last" in stderr
        return  # resuming from here is resuming from last.ckpt, as after SIGKILL
    assert torch.load(last, weights_only=True)["epoch"] < 2
    assert not list(last.parent.glob(".*partial*"))
    _run("m2l-train", *common, f"hydra.run.dir={killed}", "ckpt_path=last")
    whole, resumed = _metrics(_uninterrupted(shared, task)), _metrics(killed)
    assert resumed["val/loss"] == pytest.approx(whole["val/loss"], abs=1e-6)
    for name, value in whole.items():
        if name.startswith("val/bleu"):
            assert resumed[name] == value


def test_config_mistakes_get_one_line_saying_what_to_pass(shared: dict, tmp_path: Path) -> None:
    out = f"paths.output_root={shared['root'] / 'out'}"
    kitml = _run("m2l-train", "data=kitml", out, f"hydra.run.dir={tmp_path / 'a'}", check=False)
    assert kitml.returncode == 1 and "m2l-train: error: data.path is required: the KIT-ML release" in kitml.stderr
    assert "MissingMandatoryValue" not in kitml.stderr + kitml.stdout
    moved = _run("m2l-train", "data=kitml", "data.path=/no/such.zip", out, f"hydra.run.dir={tmp_path / 'b'}",
                 check=False)  # fmt: skip
    assert "m2l-train: error: data.path does not exist: /no/such.zip" in moved.stderr
    assert "Error in call to target" not in moved.stderr
    lr = _run("m2l-train", "experiment=smoke", "model.optim.lr=abc", out, f"hydra.run.dir={tmp_path / 'c'}",
              check=False)  # fmt: skip
    assert "model.optim.lr must be a positive number, got 'abc'" in lr.stderr and "Traceback" not in lr.stderr
    evaluation = _run("m2l-eval", f"hydra.run.dir={tmp_path / 'd'}", check=False)
    assert evaluation.returncode == 1 and "m2l-eval: error: ckpt_path is required" in evaluation.stderr


@pytest.mark.slow
def test_two_runs_started_together_on_a_fresh_output_root_share_one_corpus(tmp_path: Path) -> None:
    root = tmp_path / "out"
    runs = [start_tool("m2l-train", *SETTINGS, "trainer.max_epochs=1", "trainer.limit_train_batches=1",
                       "trainer.limit_val_batches=1", f"paths.output_root={root}",
                       f"hydra.run.dir={tmp_path / name}") for name in ("a", "b")]  # fmt: skip
    errors = [p.communicate()[1] for p in runs]
    assert [p.returncode for p in runs] == [0, 0], errors
    releases = [p for p in (root / "data").iterdir() if p.is_dir()]
    assert len(releases) == 1 and not [p for p in (root / "data").iterdir() if p.name.startswith(".")]
    caches = list((root / "cache").glob("corpus-*.pt"))
    assert len(caches) == 1 and (caches[0].parent / (caches[0].name + ".sha256")).is_file()
    assert _metrics(tmp_path / "a")["val/loss"] == pytest.approx(_metrics(tmp_path / "b")["val/loss"], abs=1e-6)
