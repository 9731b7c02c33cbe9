"""End to end: the smoke experiment through m2l-train and m2l-eval, as a user runs them."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

BIN = Path(sys.executable).parent


def _run(tool: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = {**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true", "WANDB_DISABLE_GIT": "true"}
    result = subprocess.run([str(BIN / tool), *args], capture_output=True, text=True, env=env)
    if check and result.returncode != 0:
        raise AssertionError(f"{tool} failed ({result.returncode}):\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    if not (BIN / "m2l-train").exists():
        pytest.skip("m2l-train is not installed in this environment")
    root = tmp_path_factory.mktemp("smoke")
    out, run = root / "outputs", root / "run"
    _run("m2l-train", "experiment=smoke", "logger=[csv,wandb]", f"paths.output_root={out}", f"hydra.run.dir={run}")
    return {"root": root, "out": out, "run": run}


def test_smoke_training_writes_checkpoints_metrics_and_logs(smoke_run):
    run = smoke_run["run"]
    assert (run / "checkpoints" / "last.ckpt").is_file()
    assert torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)["epoch"] == 1  # the final epoch
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["task"] == "m2l" and metrics["epochs"] == 2
    assert Path(metrics["best_checkpoint"]).name.startswith("epoch_")
    assert 0.0 <= metrics["metrics"]["val/bleu_rank1"] <= 1.0
    assert (run / ".hydra" / "config.yaml").is_file()
    assert list((run / "wandb").glob("offline-run-*/run-*.wandb"))
    assert "val/loss" in (run / "csv" / "metrics.csv").read_text()


def test_smoke_evaluation_writes_the_tables(smoke_run):
    out = smoke_run["root"] / "eval"
    result = _run("m2l-eval", f"ckpt_path={smoke_run['run']}", f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={out}")
    assert "| Train |" in result.stdout and "| Test |" in result.stdout
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "m2l"
    for split in ("train", "test"):
        assert len(results["bleu"][split]) == 5
        assert all(0.0 <= v <= 1.0 for v in results["bleu"][split])
        assert set(results["baselines"][split]) == {"most_frequent_sentence", "nearest_neighbour"}
        assert 0.0 <= results["semantic_accuracy"][split]["kind"] <= 1.0
    lines = [json.loads(line) for line in (out / "hypotheses.jsonl").read_text().splitlines()]
    assert {line["split"] for line in lines} == {"train", "test"}
    for line in lines:
        scores = [h["log_prob"] for h in line["hypotheses"]]
        assert len(scores) == 5 and scores == sorted(scores, reverse=True) and line["references"]
    assert (out / "results.md").read_text().startswith("# Motion to language")


def test_killed_run_resumes_from_last_checkpoint(smoke_run):
    run = smoke_run["run"]
    before = torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)
    _run("m2l-train", "experiment=smoke", "trainer.max_epochs=3", "ckpt_path=last",
         f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={run}")  # fmt: skip
    after = torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)
    assert (before["epoch"], after["epoch"]) == (1, 2)
    assert after["global_step"] == before["global_step"] + 4  # one more epoch of 4 batches, nothing redone
    assert json.loads((run / "metrics.json").read_text())["epochs"] == 3


def test_eval_errors_are_clear(smoke_run, tmp_path: Path):
    missing = _run("m2l-eval", f"ckpt_path={tmp_path}/none.ckpt", f"hydra.run.dir={tmp_path}/e1", check=False)
    assert missing.returncode != 0 and "checkpoint not found" in missing.stderr
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    junk = _run("m2l-eval", f"ckpt_path={tmp_path}/junk.ckpt", f"hydra.run.dir={tmp_path}/e2", check=False)
    assert junk.returncode != 0 and "cannot read checkpoint" in junk.stderr
    torch.save({"m2l_l2m": {"task": "l2m"}}, tmp_path / "other.ckpt")
    other = _run("m2l-eval", f"ckpt_path={tmp_path}/other.ckpt", f"hydra.run.dir={tmp_path}/e3", check=False)
    assert other.returncode != 0 and "'l2m'" in other.stderr


def test_train_with_a_missing_kitml_path_is_a_clear_error(tmp_path: Path):
    result = _run("m2l-train", "data=kitml", f"data.path={tmp_path}/2016-10-10.zip", f"hydra.run.dir={tmp_path}/r",
                  check=False)  # fmt: skip
    assert result.returncode != 0
    assert "data.path does not exist" in result.stderr + result.stdout
