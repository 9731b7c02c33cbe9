"""End to end: the smoke experiment through m2l-train and m2l-eval, as a user runs them."""

import json
import math
from pathlib import Path

import pytest
import torch
from helpers import SMALL_NET
from helpers import run_tool as _run

from m2l_l2m.data.synthetic import attributes
from m2l_l2m.metrics.bleu import corpus_bleu


def test_smoke_training_writes_checkpoints_metrics_and_logs(smoke_run):
    run = smoke_run["run"]
    assert (run / "checkpoints" / "last.ckpt").is_file()
    assert torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)["epoch"] == 1  # the final epoch
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["task"] == "m2l" and metrics["epochs"] == 2
    assert Path(metrics["best_checkpoint"]).name.startswith("epoch_")
    assert 0.0 <= metrics["metrics"]["val/bleu_rank1"] <= 1.0
    assert (run / ".hydra" / "config.yaml").is_file()
    assert "val/loss" in (run / "csv" / "metrics.csv").read_text()
    history = json.loads((run / "history.json").read_text())["epochs"]
    assert [r["epoch"] for r in history] == [0, 1]
    assert history[-1]["metrics"]["val/bleu_rank1"] == pytest.approx(metrics["metrics"]["val/bleu_rank1"])
    assert (run / "curves.png").stat().st_size > 1000
    assert (run / "analysis" / "tsne_m2l_val_kind.png").is_file()


def test_smoke_training_logs_to_an_offline_wandb_run(smoke_run):
    runs = list((smoke_run["run"] / "wandb").glob("offline-run-*"))
    assert len(runs) == 1
    log = next(runs[0].glob("run-*.wandb")).read_bytes()  # the run's record log, synced later by `wandb sync`
    for key in (b"val/loss", b"val/bleu_rank1", b"val/bleu_rank5", b"train/loss_epoch", b"val/examples"):
        assert key in log, key
    assert b"encoder_units" in log  # the resolved config
    images = {p.parent.name + "/" + p.name.split("_")[0] for p in (runs[0] / "files" / "media").rglob("*.png")}
    assert {"images/curves", "analysis/tsne"} <= images


def test_smoke_evaluation_writes_the_tables(smoke_run):
    out = smoke_run["root"] / "eval"
    result = _run(
        "m2l-eval", f"ckpt_path={smoke_run['run']}", f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={out}"
    )
    assert "| Train |" in result.stdout and "| Test |" in result.stdout
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "m2l"
    for split in ("train", "test"):
        assert len(results["bleu"][split]) == 5
        assert all(0.0 <= v <= 1.0 for v in results["bleu"][split])
        assert set(results["baselines"][split]) == {"most_frequent_sentence", "nearest_neighbour"}
        assert 0.0 <= results["semantic_accuracy"][split]["kind"] <= 1.0
        sure = results["uncertainty"][split]
        interval = sure["bleu_rank1"]
        assert interval["value"] == pytest.approx(results["bleu"][split][0], abs=1e-6)
        assert 0.0 <= interval["low"] <= interval["high"] <= 1.0 and sure["resamples"] == 1000
        assert sure["reference_agreement"]["rows"] > 0
        captions = results["captions"][split]
        assert set(captions) == {"bleu1", "bleu4", "rouge_l", "cider"}
        assert captions["bleu4"] == pytest.approx(results["bleu"][split][0], abs=1e-6)  # the same rank-1 BLEU-4
        assert captions["bleu1"] >= captions["bleu4"] and 0.0 <= captions["rouge_l"] <= 1.0 and captions["cider"] >= 0
        assert results["rouge_l"][split] == captions["rouge_l"] and results["cider"][split] == captions["cider"]
    lines = [json.loads(line) for line in (out / "hypotheses.jsonl").read_text().splitlines()]
    assert {line["split"] for line in lines} == {"train", "test"}
    for line in lines:
        scores = [h["log_prob"] for h in line["hypotheses"]]
        assert len(scores) == 5 and scores == sorted(scores, reverse=True) and line["references"]
    markdown = (out / "results.md").read_text()
    assert markdown.startswith("# Motion to language") and "| BLEU@1 | BLEU@4 | ROUGE-L | CIDEr |" in markdown


@pytest.mark.slow
def test_killed_run_resumes_from_last_checkpoint(smoke_run):
    run = smoke_run["run"]
    before = torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)
    _run("m2l-train", "experiment=smoke", "trainer.max_epochs=3", "ckpt_path=last",
         f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={run}")  # fmt: skip
    after = torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)
    assert (before["epoch"], after["epoch"]) == (1, 2)
    assert after["global_step"] == before["global_step"] + 4  # one more epoch of 4 batches, nothing redone
    assert json.loads((run / "metrics.json").read_text())["epochs"] == 3
    history = json.loads((run / "history.json").read_text())["epochs"]  # carried in the checkpoint
    assert [r["epoch"] for r in history] == [0, 1, 2]


def test_eval_errors_are_clear(smoke_run, tmp_path: Path):
    missing = _run("m2l-eval", f"ckpt_path={tmp_path}/none.ckpt", f"hydra.run.dir={tmp_path}/e1", check=False)
    assert missing.returncode != 0 and "checkpoint not found" in missing.stderr
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    junk = _run("m2l-eval", f"ckpt_path={tmp_path}/junk.ckpt", f"hydra.run.dir={tmp_path}/e2", check=False)
    assert junk.returncode != 0 and "cannot read checkpoint" in junk.stderr
    torch.save({"m2l_l2m": {"task": "dance"}}, tmp_path / "other.ckpt")
    other = _run("m2l-eval", f"ckpt_path={tmp_path}/other.ckpt", f"hydra.run.dir={tmp_path}/e3", check=False)
    assert other.returncode != 0 and "unknown task 'dance'" in other.stderr
    torch.save({"state_dict": {}}, tmp_path / "foreign.ckpt")
    foreign = _run("m2l-eval", f"ckpt_path={tmp_path}/foreign.ckpt", f"hydra.run.dir={tmp_path}/e4", check=False)
    assert foreign.returncode != 0 and "not a checkpoint of m2l-train" in foreign.stderr
    level = _run("m2l-eval", f"ckpt_path={smoke_run['run']}", "bootstrap.level=1.5", f"hydra.run.dir={tmp_path}/e5",
                 check=False)  # fmt: skip
    assert level.returncode != 0 and "bootstrap: level must lie in (0, 1), got 1.5" in level.stderr
    assert not (tmp_path / "e5" / "results.json").exists()


def test_train_with_a_missing_kitml_path_is_a_clear_error(tmp_path: Path):
    result = _run("m2l-train", "data=kitml", f"data.path={tmp_path}/2016-10-10.zip", f"hydra.run.dir={tmp_path}/r",
                  check=False)  # fmt: skip
    assert result.returncode != 0
    assert "data.path does not exist" in result.stderr + result.stdout


def test_l2m_smoke_trains_with_the_round_trip(l2m_run):
    metrics = json.loads((l2m_run / "metrics.json").read_text())
    assert metrics["task"] == "l2m" and metrics["epochs"] == 2
    assert all(0.0 <= metrics["metrics"][f"val/rt_bleu_rank{k}"] <= 1.0 for k in range(1, 6))
    ckpt = torch.load(l2m_run / "checkpoints" / "last.ckpt", weights_only=False)
    assert ckpt["m2l_l2m"]["task"] == "l2m"
    assert not any(key.startswith("_describer") for key in ckpt["state_dict"])  # the m2l model is not saved
    plots = sorted(p.name for p in (l2m_run / "plots").glob("trajectories_*.png"))
    assert plots == [f"trajectories_epoch00{e}_{i}.png" for e in (0, 1) for i in (0, 1)]  # 2 sentences an epoch
    strips = sorted(p.name for p in (l2m_run / "plots").glob("filmstrip_*.png"))
    assert strips == [f"filmstrip_epoch00{e}_{i}.png" for e in (0, 1) for i in (0, 1)]
    assert (l2m_run / "analysis" / "tsne_l2m_val_kind.png").is_file()


@pytest.mark.slow
def test_l2m_evaluation_writes_tables_3_and_4(smoke_run, l2m_run):
    out = smoke_run["root"] / "eval_l2m"
    result = _run("m2l-eval", f"ckpt_path={l2m_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}",
                  f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={out}")  # fmt: skip
    assert "table 3" in result.stdout and "table 4" in result.stdout
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "l2m"
    for split in ("train", "test"):
        assert len(results["roundtrip_bleu"][split]) == 5
        assert all(0.0 <= v <= 1.0 for v in results["roundtrip_bleu"][split])
        assert len(results["relative"][split]) == 5
        semantic = results["semantic_accuracy"][split]
        assert len(semantic["kind_by_rank"]) == 5 and semantic["kind_by_rank"][0] == semantic["kind"]  # rank 1
        assert semantic["kind_all_ranks"] <= min(semantic["kind_by_rank"])
    lines = [json.loads(line) for line in (out / "roundtrip.jsonl").read_text().splitlines()]
    assert len(lines[0]["roundtrip"]) == 5
    for split in ("train", "test"):  # the direction score of the sentences that name one, counted from the file
        both = [r for r in lines if r["split"] == split and attributes(r["sentence"])["direction"]
                and attributes(r["roundtrip"][0]["text"])["direction"]]  # fmt: skip
        assert results["semantic_accuracy"][split]["sentence_direction_named"] == len(both)
    for split in ("train", "test"):  # the round-trip BLEU recomputes from the file alone
        rows = [r for r in lines if r["split"] == split]
        per_rank = [[r["roundtrip"][k]["text"] for r in rows] for k in range(5)]
        recomputed = [corpus_bleu(hyps, [r["references"] for r in rows]) for hyps in per_rank]
        assert recomputed == pytest.approx(results["roundtrip_bleu"][split], abs=1e-6)
        assert all(r["sentence"] in r["references"] for r in rows)
        fidelity = results["kind_fidelity"][split]
        assert fidelity["n"] == len(rows) and 0.0 <= fidelity["rank1"] <= fidelity["any"] <= 1.0
        assert sum(fidelity["predicted"].values()) == len(rows)
        assert 0.0 <= fidelity["all"] <= fidelity["rank1"]
        assert "all" in results["generated_vs_recorded"][split]
        spread = results["rank_spread"][split]
        assert spread["ranks"] >= 0 and spread["ratio"] == pytest.approx(spread["ranks"] / spread["recorded"])
        counts = results["count_fidelity"][split]
        assert counts["n"] <= sum(attributes(r["sentence"])["count"] is not None for r in rows)
    assert "Kind fidelity" in result.stdout


def test_analyze_generation_writes_tables_and_pictures(l2m_run, tmp_path: Path):
    result = _run("m2l", "analyze", "generation", str(l2m_run), "--split", "test", "--out", str(tmp_path))
    assert "Does the decoder use the sentence?" in result.stdout
    d = json.loads((tmp_path / "diagnosis.json").read_text())
    assert d["split"] == "test" and d["sentences"] > 0
    swap = d["context_swap"]
    assert swap["gap"] == pytest.approx(swap["log_likelihood_per_frame_own"] - swap["log_likelihood_per_frame_swapped"])
    mirror = d["mirror_swap"]  # the tiny corpus has sentences that name a side or a direction
    assert mirror["sentences"] > 0 and sum(k["sentences"] for k in mirror["per_kind"].values()) == mirror["sentences"]
    own, mirrored = mirror["log_likelihood_per_frame_own"], mirror["log_likelihood_per_frame_mirrored"]
    assert mirror["gap"] == pytest.approx(own - mirrored) and own != mirrored
    assert "Does it use the side and direction words?" in result.stdout
    assert len(d["error_by_second"]["teacher_forced_rmse"]) == 10
    assert d["error_by_second"]["teacher_forced_rmse"][0] > 0
    kinds = [k for k in d["per_kind"] if k != "all"]
    assert kinds and all((tmp_path / f"trajectories_{k}.png").stat().st_size > 1000 for k in kinds)
    assert (tmp_path / "error_over_time.png").is_file() and (tmp_path / "diagnosis.md").is_file()
    wrong = _run("m2l", "analyze", "generation", str(l2m_run.parent / "run"), check=False)
    assert wrong.returncode != 0 and "language-to-motion" in wrong.stderr


def test_l2m_needs_a_motion_to_language_round_trip_checkpoint(smoke_run, l2m_run, tmp_path: Path):
    none = _run("m2l-eval", f"ckpt_path={l2m_run}", f"hydra.run.dir={tmp_path}/a", check=False)
    assert none.returncode != 0 and "needs roundtrip.m2l_ckpt" in none.stderr
    wrong = _run("m2l-eval", f"ckpt_path={l2m_run}", f"roundtrip.m2l_ckpt={l2m_run}/checkpoints/last.ckpt",
                 f"hydra.run.dir={tmp_path}/b", check=False)  # fmt: skip
    assert wrong.returncode != 0 and "must be a motion-to-language checkpoint" in wrong.stderr
    missing = _run("m2l-train", "experiment=smoke", "task=l2m", f"roundtrip.m2l_ckpt={tmp_path}/none.ckpt",
                   f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={tmp_path}/c", check=False)  # fmt: skip
    assert missing.returncode != 0 and "roundtrip.m2l_ckpt not found" in missing.stderr + missing.stdout


@pytest.mark.slow
def test_generate_writes_ranked_mmm_files_and_reports_unknown_words(l2m_run, tmp_path: Path):
    from m2l_l2m.data.mmm import read_mmm

    ckpt = l2m_run / "checkpoints" / "last.ckpt"
    result = _run("m2l", "generate", str(ckpt), "A person strolls zorbly.", "--out", str(tmp_path / "g"))
    assert "encoded as UNK: zorbly" in result.stderr  # the conf's default reads "strolls" through WordNet
    assert "read through WordNet (not in training): strolls as walks" in result.stderr
    files = sorted((tmp_path / "g").glob("rank*_mmm.xml"))
    assert len(files) == 5
    motion = read_mmm(files[0])
    assert motion.joint_angles.shape[1] == 44 and abs(motion.frame_rate - 100.0) < 1e-6
    empty = _run("m2l", "generate", str(ckpt), " ?! ", check=False)
    assert empty.returncode != 0 and "no words" in empty.stderr


def test_generate_renders_the_ranks_with_their_round_trip_descriptions(smoke_run, l2m_run, tmp_path: Path):
    from PIL import Image

    result = _run("m2l", "generate", str(l2m_run), "a person walks forward", "--width", "3", "--render",
                  "--describe", str(smoke_run["run"]), "--out", str(tmp_path))  # fmt: skip
    lines = [line for line in result.stdout.splitlines() if line[:2] in ("1.", "2.", "3.")]
    assert len(lines) == 3 and all(line.count('"') == 2 for line in lines)  # each with its description
    with Image.open(tmp_path / "ranks.gif") as gif:
        assert gif.n_frames >= 1 and gif.size[0] > 2 * gif.size[1]  # three figures side by side
    wrong = _run("m2l", "generate", str(l2m_run), "a person walks", "--describe", str(l2m_run), check=False)
    assert wrong.returncode == 2 and "motion-to-language" in wrong.stderr and "Traceback" not in wrong.stderr


@pytest.mark.slow
def test_tsne_pictures_from_a_tiny_checkpoint(smoke_run, tmp_path: Path):
    result = _run("m2l", "analyze", "tsne", str(smoke_run["run"]), "--out", str(tmp_path), "--split", "train")
    assert (tmp_path / "tsne_m2l_train_kind.png").stat().st_size > 1000
    assert "wrote" in result.stdout and "deprecated" not in result.stderr
    # the old key=value spelling still works for one release, with a deprecation message
    old = _run("m2l", "analyze", "tsne", f"ckpt_path={smoke_run['run']}", f"out={tmp_path / 'old'}", "split=train")
    assert (tmp_path / "old" / "tsne_m2l_train_kind.png").is_file() and "deprecated" in old.stderr
    bad = _run("m2l", "analyze", "tsne", "checkpoint=x", check=False)
    assert bad.returncode != 0 and "expected key=value" in bad.stderr


@pytest.mark.slow
def test_multirun_gives_one_job_folder_with_metrics_per_value(smoke_run, tmp_path: Path):
    sweep = tmp_path / "sweep"
    _run("m2l-train", "-m", "experiment=smoke", "logger=[csv,wandb]", "model.optim.lr=1e-3,3e-3", *SMALL_NET,
         "callbacks.tsne=null", "callbacks.generated_motions=null", f"paths.output_root={smoke_run['out']}",
         f"hydra.sweep.dir={sweep}")  # fmt: skip
    jobs = sorted(p.name for p in sweep.iterdir() if p.is_dir())
    assert jobs == ["0", "1"]
    for job in jobs:
        metrics = json.loads((sweep / job / "metrics.json").read_text())
        assert "val/loss" in metrics["metrics"]
    lrs = [json.loads((sweep / j / "metrics.json").read_text())["metrics"]["lr-NAdam"] for j in jobs]
    assert lrs == pytest.approx([1e-3, 3e-3])
    runs = [list((sweep / j / "wandb").glob("offline-run-*")) for j in jobs]
    assert [len(r) for r in runs] == [1, 1]  # each job its own wandb run, finished before the next
    assert runs[0][0].name.split("-")[-1] != runs[1][0].name.split("-")[-1]


@pytest.mark.parametrize("task", ["m2l", pytest.param("l2m", marks=pytest.mark.slow)])  # l2m: 6-12 s
def test_bf16_autocast_trains_both_directions_with_finite_losses(task: str, smoke_run, tmp_path: Path):
    """What `trainer=gpu trainer.precision=bf16-mixed` does on a GPU, checked with CPU autocast: the
    same run in float32 and in bf16 autocast; finite losses, close to each other but not equal."""
    extra = [f"roundtrip.m2l_ckpt={smoke_run['run']}"] if task == "l2m" else []
    runs = {}
    for precision in ("32-true", "bf16-mixed"):
        run = tmp_path / precision
        _run("m2l-train", "experiment=smoke", f"task={task}", f"trainer.precision={precision}", "logger=none",
             "callbacks.tsne=null", "callbacks.generated_motions=null", *SMALL_NET, *extra,
             f"paths.output_root={smoke_run['out']}", f"hydra.run.dir={run}")  # fmt: skip
        runs[precision] = json.loads((run / "metrics.json").read_text())["metrics"]
    bf16, float32 = runs["bf16-mixed"], runs["32-true"]
    losses = {k: v for k, v in bf16.items() if "loss" in k}
    assert losses and all(math.isfinite(v) for v in losses.values()), losses
    assert bf16["val/loss"] != float32["val/loss"]  # autocast was on
    assert bf16["val/loss"] == pytest.approx(float32["val/loss"], rel=0.02)
