"""data.root_features=true end to end on the tiny corpus: the corpus, both directions training a few
batches, the round trip between them, and the export of a generated motion with its trajectory."""

from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
from helpers import REAL_MMM, write_record

from m2l_l2m.data.corpus import CorpusConfig, build_corpus
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.mmm import format_mmm, parse_mmm, read_mmm
from m2l_l2m.data.motion import NormStats
from m2l_l2m.data.root import ROOT_FEATURES, MotionLayout, root_velocity_features
from m2l_l2m.decoding.generate import to_mmm, to_radians
from m2l_l2m.lit.l2m_module import L2MModule, reader_input
from m2l_l2m.lit.m2l_module import M2LModule

L2M_NET = {"encoder_units": 8, "embedding_size": 8, "decoder_layers": 2, "decoder_units": 16, "components": 3}
M2L_NET = {"encoder_units": 8, "decoder_units": 16, "embedding_size": 8}


def _trainer(tmp_path: Path) -> L.Trainer:
    return L.Trainer(max_epochs=1, limit_train_batches=3, limit_val_batches=1, logger=False,
                     enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip


@pytest.fixture(scope="module")
def dm(tiny_release: Path) -> MotionLanguageDataModule:
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=8,
                                      train_offsets=[0], root_features=True)  # fmt: skip
    module.setup()
    return module


def test_the_corpus_carries_the_root_block_z_scored(dm: MotionLanguageDataModule, tiny_release: Path):
    c = dm.corpus
    assert dm.num_joints == 48 and dm.checkpoint_state()["root_features"] == list(ROOT_FEATURES)
    first = c.motion_ids[0]
    raw = root_velocity_features(read_mmm(tiny_release / f"{first}_mmm.xml"))
    np.testing.assert_allclose(c.joints[0][:, 44:].numpy(), c.norm.normalize(np.pad(raw, ((0, 0), (44, 0))))[:, 44:],
                               atol=1e-5)  # fmt: skip
    train = torch.cat([c.joints[i] for i in c.splits["train"]])
    assert train[:, 44:].mean(0).abs().max() < 1e-3 and (train[:, 44:].std(0) - 1).abs().max() < 1e-3
    plain = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None)
    plain.setup()
    assert plain.num_joints == 44 and plain.checkpoint_state()["root_features"] == []
    torch.testing.assert_close(plain.corpus.joints[0], c.joints[0][:, :44])


def test_a_record_without_a_root_is_named_or_skipped(tmp_path: Path):
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["a person walks"])
    rootless = read_mmm(REAL_MMM)
    rootless.root_position = None
    (tmp_path / "rootless.xml").write_text(format_mmm(rootless))
    write_record(folder, "00002", tmp_path / "rootless.xml", ["a person walks"])
    config = CorpusConfig(path=str(folder), split_fractions=(1.0, 0.0, 0.0), root_features=True)
    with pytest.raises(DataFormatError, match=r"00002_mmm\.xml: record 00002 MotionFrames: has no <RootPosition>"):
        build_corpus(config)
    corpus = build_corpus(CorpusConfig(**{**config.__dict__, "on_error": "skip"}))
    assert corpus.motion_ids == ["00001"] and [s.id for s in corpus.skipped] == ["00002"]
    assert corpus.skipped[0].file.endswith("00002_mmm.xml")  # the file alone, the record in the message


def test_both_directions_train_and_the_round_trip_reads_the_generated_root(dm, tmp_path: Path):
    m2l = M2LModule(dm.checkpoint_state(), net=M2L_NET, decoding={"width": 2, "max_length": 6})
    m2l_trainer = _trainer(tmp_path)
    m2l_trainer.fit(m2l, datamodule=dm)
    m2l_trainer.save_checkpoint(tmp_path / "root_m2l.ckpt")
    assert m2l.model.cfg.motion_features == 49
    l2m = L2MModule(dm.checkpoint_state(), net=L2M_NET, generation={"width": 2, "samples": 2, "max_length": 8})
    trainer = _trainer(tmp_path)
    trainer.fit(l2m, datamodule=dm)
    assert torch.isfinite(trainer.callback_metrics["val/loss"]) and l2m.model.cfg.motion_features == 49
    batch = next(iter(dm.eval_dataloader("test", "annotations")))
    result, described = l2m.generate_and_describe(batch.words[:2], batch.word_lengths[:2], m2l.eval())
    assert result.frames.shape[-1] == 49 and len(described) == 2 and len(described[0]) == 2
    motion = to_mmm(to_radians(result.frames[0, 0], max(1, int(result.lengths[0, 0])), l2m.norm), l2m.layout)
    assert motion.joint_angles.shape[1] == 44 and motion.root_position.shape == (motion.num_frames, 3)
    back = parse_mmm(format_mmm(motion))
    np.testing.assert_allclose(back.root_position, motion.root_position)
    # a language-to-motion model without the block cannot be judged by this one: refused up front
    plain_state = {**dm.checkpoint_state(), "root_features": [], "norm": NormStats(
        dm.norm.mean[:44], dm.norm.std[:44]).to_dict()}  # fmt: skip
    with pytest.raises(ValueError, match="trained with data.root_features=true"):
        L2MModule(plain_state, net=L2M_NET, roundtrip_m2l_ckpt=str(tmp_path / "root_m2l.ckpt"))


def test_the_judge_input_drops_a_root_block_it_does_not_read_and_refuses_one_it_lacks():
    joints = tuple(f"j{i}" for i in range(3))
    plain, rooted = MotionLayout(joints), MotionLayout(joints, ROOT_FEATURES)
    norm7 = NormStats(np.arange(7, dtype=np.float32), np.full(7, 2.0, np.float32))
    judge3 = NormStats(np.zeros(3, np.float32), np.ones(3, np.float32))
    frames = torch.ones(1, 2, 8)
    frames[0, 1] = 0.0  # a padded step stays zero
    out = reader_input(frames, rooted, norm7, plain, judge3)
    assert out.shape == (1, 2, 4)
    assert out[0, 0].tolist() == [2.0, 3.0, 4.0, 1.0] and out[0, 1].tolist() == [0.0] * 4  # 1*2+mean, flag
    with pytest.raises(ValueError, match="trained with data.root_features=true, this language-to-motion model without"):
        reader_input(torch.ones(1, 2, 4), plain, judge3, rooted, norm7)
    with pytest.raises(ValueError, match="other joints"):
        reader_input(frames, rooted, norm7, MotionLayout(("a", "b", "c"), ROOT_FEATURES), norm7)


def test_export_integrates_the_root_block():
    layout = MotionLayout(tuple(f"j{i}_joint" for i in range(44)), ROOT_FEATURES)
    features = np.zeros((11, 48), np.float32)
    features[:, 44] = 1.0  # 1 m/s forward for 1 s, facing +y
    features[:, 47] = np.pi / 2  # while turning left at 90 degrees per second
    motion = to_mmm(features, layout)
    assert motion.num_frames == 101 and motion.joint_angles.shape == (101, 44)
    assert motion.root_rotation[-1, 2] == pytest.approx(np.pi / 2)
    # a quarter circle of radius 2/pi m: it ends 0.64 m ahead and 0.64 m to the left (-x)
    assert motion.root_position[-1, :2] == pytest.approx([-636.6, 636.6], abs=25.0)
    assert motion.root_position[0].tolist() == [0.0, 0.0, 927.5]
    with pytest.raises(ValueError, match="expected 48 feature columns"):
        to_mmm(features[:, :44], layout)


def test_the_joint_angle_judge_of_a_root_model_is_the_judge_of_a_plain_one(dm, tiny_release: Path):
    """``m2l-eval``'s "joint angles only" row judges a root model's motions as a model without root
    features would be judged: the same forest, the same verdicts."""
    from m2l_l2m.evaluation.kind_judging import recorded_motions, train_kind_judge
    from m2l_l2m.evaluation.reports import fidelity_markdown

    plain = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, train_offsets=[0])
    plain.setup()
    motions, _ = recorded_motions(plain, "test")
    assert train_kind_judge(dm, 44).predict(motions) == train_kind_judge(plain).predict(motions)
    score = {"rank1": 0.25, "any": 0.5, "all": 0.0, "n": 4, "predicted": {"walk": 3, "run": 1}}
    table = "\n".join(fidelity_markdown({"kind_fidelity": {"test": score}, "kind_fidelity_joints": {"test": score}}))
    assert "| Test, joint angles only | 25.0% | 50.0% | 0.0% | 4 | walk 3, run 1 |" in table


@pytest.mark.slow
def test_m2l_eval_judges_a_root_model_with_a_plain_judge(dm, smoke_run, tmp_path: Path):
    """A language-to-motion model with root features, judged by the smoke run's motion-to-language
    model without them: the round trip and the judge's own BLEU on the recorded motions drop the
    root block; the joints-only kind judge is reported beside the full one."""
    import json

    from helpers import run_tool

    l2m = L2MModule(dm.checkpoint_state(), net=L2M_NET, generation={"width": 2, "samples": 2, "max_length": 8})
    trainer = _trainer(tmp_path)
    trainer.fit(l2m, datamodule=dm)
    trainer.save_checkpoint(tmp_path / "root_l2m.ckpt")
    out = tmp_path / "eval"
    run_tool("m2l-eval", f"ckpt_path={tmp_path / 'root_l2m.ckpt'}", f"roundtrip.m2l_ckpt={smoke_run['run']}",
             "splits=[test]", f"hydra.run.dir={out}")  # fmt: skip
    results = json.loads((out / "results.json").read_text())
    assert len(results["roundtrip_bleu"]["test"]) == 2 and len(results["m2l_bleu"]["test"]) == 5
    assert results["kind_fidelity"]["test"]["n"] == results["kind_fidelity_joints"]["test"]["n"] > 0
