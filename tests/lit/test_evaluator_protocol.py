"""The text-motion evaluator and the field's protocol end to end on the tiny corpus, through
m2l-train and m2l-eval as a user runs them."""

import json
from pathlib import Path

import pytest
from helpers import run_tool as _run

QUIET = ["callbacks.tsne=null", "callbacks.generated_motions=null"]


@pytest.fixture(scope="module")
def evaluator_run(smoke_run) -> Path:
    run = smoke_run["root"] / "evaluator"
    _run("m2l-train", "experiment=smoke", "task=evaluator", *QUIET, f"paths.output_root={smoke_run['out']}",
         f"hydra.run.dir={run}")  # fmt: skip
    return run


def test_the_evaluator_trains_and_scores_recorded_pairs(evaluator_run, smoke_run):
    assert json.loads((evaluator_run / "metrics.json").read_text())["task"] == "evaluator"
    out = smoke_run["root"] / "evaluator_eval"
    _run("m2l-eval", f"ckpt_path={evaluator_run}", "splits=[train]", "protocol.repeats=3", f"hydra.run.dir={out}")
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "evaluator"
    real, mismatched = results["real"]["train"], results["mismatched"]["train"]
    for row in (real, mismatched):
        assert {"top1", "top2", "top3", "fid", "mm_dist", "diversity"} <= set(row)
        assert 0 <= row["top1"]["mean"] <= row["top2"]["mean"] <= row["top3"]["mean"] <= 1
    assert real["sentences"] >= 32
    assert (out / "results.md").read_text().startswith("# The text-motion evaluator")


def test_m2l_eval_adds_the_protocol_to_a_language_to_motion_evaluation(evaluator_run, l2m_run, smoke_run):
    out = smoke_run["root"] / "l2m_protocol"
    _run("m2l-eval", f"ckpt_path={l2m_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}",
         f"protocol.evaluator={evaluator_run}", "splits=[train]", "protocol.split=train", "protocol.repeats=3",
         "protocol.mm_sentences=4", f"hydra.run.dir={out}")  # fmt: skip
    protocol = json.loads((out / "protocol.json").read_text())
    assert protocol["split"] == "train" and protocol["times"] == 3 and protocol["sentences"] >= 32
    assert set(protocol["real"]) == {"top1", "top2", "top3", "fid", "mm_dist", "diversity"}
    model = protocol["models"]["l2m"]
    assert model["multimodality"]["mean"] >= 0 and model["fid"]["mean"] >= 0
    assert all(set(v) == {"mean", "interval"} for v in model.values())
    markdown = (out / "results.md").read_text()
    assert "## The text-to-motion protocol" in markdown and "| Real |" in markdown and "| l2m |" in markdown


def test_a_protocol_split_that_is_not_evaluated_is_refused(evaluator_run, l2m_run, smoke_run):
    result = _run("m2l-eval", f"ckpt_path={l2m_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}",
                  f"protocol.evaluator={evaluator_run}", "splits=[train]", "protocol.split=test",
                  f"hydra.run.dir={smoke_run['root'] / 'refused'}", check=False)  # fmt: skip
    assert result.returncode != 0
    assert "protocol.split=test is not among splits=['train']" in result.stderr


def test_a_validation_split_too_small_for_r_precision_is_a_clear_error_when_it_chooses_the_checkpoint(
    tiny_release, tmp_path
):
    import lightning as L
    from lightning.pytorch.callbacks import ModelCheckpoint

    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.errors import ConfigError
    from m2l_l2m.lit.evaluator_module import EvaluatorModule

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=8,
                                  train_offsets=[0])  # fmt: skip
    dm.setup()
    net = {"word_size": 8, "text_units": 8, "conv_channels": 8, "motion_units": 8, "embedding": 8}
    module = EvaluatorModule(dm.checkpoint_state(), net=net)
    checkpoint = ModelCheckpoint(dirpath=tmp_path, monitor="val/r_precision_top3", mode="max")
    trainer = L.Trainer(max_epochs=1, limit_train_batches=2, logger=False, callbacks=[checkpoint],
                        enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    with pytest.raises(ConfigError, match=r"the validation split has \d+ sentences; R-precision ranks within "
                                          r"batches of 32.*monitor=val/loss"):  # fmt: skip
        trainer.fit(module, datamodule=dm)
