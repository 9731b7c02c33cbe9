"""Sweeps as a user runs them: Optuna, submitit and joblib launchers, failing jobs, DDP refusal."""

import json
from pathlib import Path

import pytest
import yaml
from helpers import BIN, SMALL_NET
from helpers import run_tool as _run

# the sweeps are the subject here, not the pictures (no t-SNE, no generated-motion plots) nor the model
SMOKE = ["experiment=smoke", "logger=csv", "callbacks.tsne=null", "callbacks.generated_motions=null", *SMALL_NET]
# Optuna sweeps the decoder's width: a small choice of its own
OPTUNA = [*(o for o in SMOKE if not o.startswith("model.net.decoder_units=")), "model.net.decoder_units=choice(16,32)"]


@pytest.fixture(scope="module")
def output_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not (BIN / "m2l-train").exists():
        pytest.skip("m2l-train is not installed in this environment")
    return tmp_path_factory.mktemp("sweeps") / "outputs"


def _jobs(sweep: Path) -> list[str]:
    return sorted((p.name for p in sweep.iterdir() if (p / ".hydra").is_dir()), key=int)


@pytest.mark.slow
def test_two_trial_optuna_sweep_finishes_and_summarises(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "optuna"
    _run("m2l-train", "hparams_search=optuna", *OPTUNA, "hydra.sweeper.n_trials=2", f"paths.output_root={output_root}",
         f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert _jobs(sweep) == ["0", "1"]
    results = yaml.safe_load((sweep / "optimization_results.yaml").read_text())
    best = max(json.loads((sweep / j / "metrics.json").read_text())["metrics"]["val/bleu_rank1"] for j in "01")
    assert results["best_value"] == pytest.approx(best)  # maximised: motion to language, BLEU rank 1
    assert set(results["best_params"]) >= {"model.net.dropout", "model.optim.lr", "model.net.decoder_units"}
    summary = _run("m2l", "sweep", "summary", str(sweep))
    assert "2 jobs (2 finished, 0 failed, 0 unfinished), by val/bleu_rank1" in summary.stdout
    rows = (sweep / "summary.csv").read_text().splitlines()
    assert rows[0].startswith("job,status,") and len(rows) == 3
    assert (sweep / "summary_model.optim.lr.png").is_file()  # a continuous axis: the two trials differ


@pytest.mark.slow  # 7.5 s: the default suite stays under 5 min; `make test-slow` runs it
def test_submitit_local_launcher_runs_the_smoke_experiment(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "submitit"
    _run("m2l-train", "-m", *SMOKE, "hydra/launcher=submitit_local", "model.net.dropout=0.2",
         f"paths.output_root={output_root}", f"hydra.sweep.dir={sweep}")  # fmt: skip
    metrics = json.loads((sweep / "0" / "metrics.json").read_text())
    assert metrics["status"] == "finished" and metrics["epochs"] == 2
    assert list((sweep / ".submitit").rglob("*_result.pkl"))  # the job went through submitit


@pytest.mark.slow  # 7.6 s, as the submitit launcher's
def test_joblib_launcher_runs_jobs_in_parallel_processes(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "joblib"
    _run("m2l-train", "-m", *SMOKE, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "model.optim.lr=1e-3,3e-3",
         f"paths.output_root={output_root}", f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert _jobs(sweep) == ["0", "1"]
    for job in "01":
        assert json.loads((sweep / job / "metrics.json").read_text())["status"] == "finished"


@pytest.mark.slow
def test_a_failing_job_is_recorded_and_the_sweep_goes_on(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "failing"
    _run("m2l-train", "-m", *SMOKE, "model.net.dropout=1.5,0.2", f"paths.output_root={output_root}",
         f"hydra.sweep.dir={sweep}")  # fmt: skip
    failed = json.loads((sweep / "0" / "metrics.json").read_text())
    assert failed["status"] == "failed" and "dropout" in failed["error"]
    assert json.loads((sweep / "1" / "metrics.json").read_text())["status"] == "finished"
    summary = _run("m2l", "sweep", "summary", str(sweep)).stdout
    assert "2 jobs (1 finished, 1 failed, 0 unfinished)" in summary
    table = (sweep / "summary.md").read_text().strip().splitlines()
    assert table[-2].startswith("| 1 | finished | 0.2 |") and table[-1].startswith("| 0 | failed: ")  # failed last


def test_relaunching_ddp_is_refused_inside_a_multirun(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "ddp"
    _run("m2l-train", "-m", *SMOKE, "trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2",
         "model.optim.lr=1e-3", f"paths.output_root={output_root}", f"hydra.sweep.dir={sweep}")  # fmt: skip
    failed = json.loads((sweep / "0" / "metrics.json").read_text())
    assert failed["status"] == "failed" and "breaks a Hydra multirun" in failed["error"]


@pytest.mark.slow
def test_a_killed_sweep_resumes_job_by_job_in_its_folder(output_root: Path, tmp_path: Path):
    import torch

    sweep = tmp_path / "resumed"
    common = ["-m", *SMOKE, "model.optim.lr=1e-3,3e-3", f"paths.output_root={output_root}", f"hydra.sweep.dir={sweep}"]
    _run("m2l-train", *common, "trainer.max_epochs=1")
    (sweep / "1" / "metrics.json").unlink()  # job 1 "killed" after its first epoch
    before = {j: (sweep / j / "metrics.json").stat().st_mtime_ns for j in ("0",)}
    _run("m2l-train", *common, "trainer.max_epochs=1", "ckpt_path=last")
    assert (sweep / "0" / "metrics.json").stat().st_mtime_ns == before["0"]  # finished: not trained again
    resumed = json.loads((sweep / "1" / "metrics.json").read_text())
    assert resumed["status"] == "finished" and resumed["epochs"] == 1
    assert torch.load(sweep / "1" / "checkpoints" / "last.ckpt", weights_only=False)["global_step"] == 2  # not 4
    _run("m2l-train", *common, "trainer.max_epochs=2", "ckpt_path=last")  # more epochs: each job goes on
    for job in "01":
        assert json.loads((sweep / job / "metrics.json").read_text())["epochs"] == 2
        assert torch.load(sweep / job / "checkpoints" / "last.ckpt", weights_only=False)["global_step"] == 4


@pytest.mark.slow  # two spawned ranks re-import torch and Lightning (9-17 s); the forked pair of
# tests/lit/test_distributed.py checks the reduction in the default suite
def test_ddp_sim_trains_inside_a_multirun(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "ddp_sim"
    _run("m2l-train", "-m", *SMOKE, "trainer=ddp_sim", "model.optim.lr=1e-3", f"paths.output_root={output_root}",
         f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert _jobs(sweep) == ["0"]  # spawned ranks do not re-run the sweep
    metrics = json.loads((sweep / "0" / "metrics.json").read_text())  # written by rank 0, which did the work
    assert metrics["status"] == "finished" and metrics["epochs"] == 2 and metrics["best"]["score"] is not None
    assert [r["epoch"] for r in json.loads((sweep / "0" / "history.json").read_text())["epochs"]] == [0, 1]


@pytest.mark.slow
def test_a_failing_optuna_trial_is_marked_failed_and_the_study_goes_on(output_root: Path, tmp_path: Path):
    sweep = tmp_path / "optuna_failing"
    result = _run("m2l-train", "hparams_search=optuna", *OPTUNA, "hydra.sweeper.n_trials=2",
                  "model.net.dropout=choice(1.5,0.2)", "hydra.sweeper.sampler.seed=6",  # trial 0 draws 1.5, trial 1 0.2
                  f"paths.output_root={output_root}", f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert "Failed experiment" in result.stdout + result.stderr
    statuses = [json.loads((sweep / j / "metrics.json").read_text())["status"] for j in "01"]
    assert statuses == ["failed", "finished"]
    results = yaml.safe_load((sweep / "optimization_results.yaml").read_text())
    assert results["best_params"]["model.net.dropout"] == 0.2
