from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
from helpers import REAL_MMM

from m2l_l2m.analysis.attention import attention_map
from m2l_l2m.cli.main import main
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.lit.m2l_module import M2LModule
from m2l_l2m.models.m2l import M2LConfig, MotionToLanguage

SMALL_NET = {"encoder_units": 8, "decoder_units": 16, "embedding_size": 8}


@pytest.fixture
def dm(tiny_release: Path, tmp_path: Path) -> MotionLanguageDataModule:
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=8)
    module.setup()
    return module


def test_checkpoint_is_self_contained(dm: MotionLanguageDataModule, tmp_path: Path):
    module = M2LModule(dm.checkpoint_state(), net=SMALL_NET, decoding={"width": 3, "max_length": 6})
    trainer = L.Trainer(max_epochs=1, limit_train_batches=2, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    trainer.save_checkpoint(tmp_path / "m.ckpt")
    raw = torch.load(tmp_path / "m.ckpt", weights_only=False)
    assert raw["m2l_l2m"]["task"] == "m2l"
    loaded = M2LModule.load_from_checkpoint(tmp_path / "m.ckpt").eval()
    assert loaded.vocab.words == dm.vocab.words
    assert loaded.norm.mean.tolist() == dm.norm.mean.tolist()
    assert loaded.hparams.data_state["data_config"]["path"] == dm.path
    batch = next(iter(dm.eval_dataloader("test", "motions")))
    module.eval()
    a = module.describe(batch.motion, batch.motion_lengths)
    b = loaded.describe(batch.motion, batch.motion_lengths)
    assert a == b and len(a[0]) == 3


def test_validation_logs_bleu_for_every_rank(dm: MotionLanguageDataModule, tmp_path: Path):
    module = M2LModule(dm.checkpoint_state(), net=SMALL_NET, decoding={"width": 5, "max_length": 6})
    trainer = L.Trainer(max_epochs=1, limit_train_batches=1, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    metrics = trainer.callback_metrics
    assert {f"val/bleu_rank{k}" for k in range(1, 6)} <= set(metrics)
    assert all(0.0 <= float(metrics[f"val/bleu_rank{k}"]) <= 1.0 for k in range(1, 6))
    assert "val/loss" in metrics and torch.isfinite(metrics["val/loss"])
    assert "val/steps_in_order" not in metrics  # a corpus of one action per motion


@pytest.fixture(scope="module")
def tiny_steps(tmp_path_factory) -> Path:
    """The synthetic corpus of several steps (preset ``tiny_steps``, seed 0), written once."""
    from m2l_l2m.data.synthetic import generate_release

    return generate_release("tiny_steps", 0, tmp_path_factory.mktemp("tiny_steps") / "tiny_steps")


@pytest.mark.slow
def test_validation_logs_the_steps_named_in_order_on_a_corpus_of_steps(tiny_steps: Path, tmp_path: Path):
    from m2l_l2m.data.synthetic.language import step_accuracy

    release = tiny_steps
    dm = MotionLanguageDataModule(source="kitml", path=str(release), cache_dir=None, batch_size=8)
    dm.setup()
    net = {**SMALL_NET, "attention": True, "input_feeding": True, "coverage": True}
    module = M2LModule(dm.checkpoint_state(), net=net, decoding={"width": 3, "max_length": 8})
    trainer = L.Trainer(max_epochs=1, limit_train_batches=2, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    module.eval()
    rank1, truths = [], []
    for batch in dm.eval_dataloader("val", "motions"):
        rank1 += [r[0].text for r in module.describe(batch.motion, batch.motion_lengths)]
        truths += [dm.corpus.meta[dm.corpus.motion_ids.index(m)]["synthetic"] for m in batch.motion_ids]
    assert sum(bool(t.get("steps")) for t in truths) >= 1
    expected = step_accuracy(rank1, truths)["seen"]["in_order"]
    assert float(trainer.callback_metrics["val/steps_in_order"]) == pytest.approx(expected)


def test_the_kind_head_trains_on_every_frame_s_step_kind(tiny_steps: Path):
    from m2l_l2m.data.datasets import KIND_INDEX
    from m2l_l2m.models.step_kinds import StepKindHead

    release = tiny_steps
    dm = MotionLanguageDataModule(source="kitml", path=str(release), cache_dir=None, batch_size=8)
    dm.setup()
    batch = next(iter(dm.train_dataloader()))
    known = batch.frame_kinds >= 0
    assert known.sum() == batch.motion_lengths.sum() and batch.frame_kinds.max() < len(KIND_INDEX)
    net = {**SMALL_NET, "step_head": True, "step_head_target": "kinds"}
    module = M2LModule(dm.checkpoint_state(), net=net, decoding={"width": 2, "max_length": 6})
    assert isinstance(module.model.step_head, StepKindHead) and module.model.cfg.step_kinds == len(KIND_INDEX)
    plain = M2LModule(dm.checkpoint_state(), net=SMALL_NET, decoding={"width": 2, "max_length": 6})
    plain.model.load_state_dict(module.model.state_dict(), strict=False)
    # the kinds' cross entropy is added: near log 15 for an untrained head
    assert module._loss(batch).item() - plain._loss(batch).item() == pytest.approx(np.log(15), abs=0.5)


def test_the_validation_loss_is_the_words_and_the_step_head_s_is_logged_beside_it(tiny_steps: Path):
    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_steps), cache_dir=None, batch_size=8)
    dm.setup()
    net = {**SMALL_NET, "step_head": True, "step_head_target": "kinds_starts", "step_head_input": "both"}
    module = M2LModule(dm.checkpoint_state(), net=net, decoding={"width": 2, "max_length": 6}, bleu_every_n_epochs=9)
    trainer = L.Trainer(logger=False, enable_progress_bar=False, enable_model_summary=False)
    logged = trainer.validate(module, datamodule=dm, verbose=False)[0]
    words, heads, weights, sizes = [], [], [], []
    module.eval()
    with torch.no_grad():
        for batch in dm.eval_dataloader("val", dm.val_views[0]):
            word_loss, head_loss = module._losses(batch)
            words.append(word_loss * (batch.word_lengths - 1).sum())
            weights.append((batch.word_lengths - 1).sum())
            heads.append(head_loss * len(batch))
            sizes.append(len(batch))
    assert logged["val/loss"] == pytest.approx(float(sum(words) / sum(weights)), rel=1e-5)
    assert logged["val/step_loss"] == pytest.approx(float(sum(heads) / sum(sizes)), rel=1e-5)
    assert logged["val/step_loss"] > 1.0  # an untrained head: near log 15 for the kinds, plus the starts'


def test_the_step_head_trains_on_the_step_starts_and_cuts_motions_into_steps(tiny_steps: Path, monkeypatch):
    from m2l_l2m.decoding import segment_describe

    release = tiny_steps
    dm = MotionLanguageDataModule(source="kitml", path=str(release), cache_dir=None, batch_size=8, step_clauses=True)
    dm.setup()
    batch = next(b for b in dm.train_dataloader() if b.step_starts is not None)
    assert batch.step_starts.shape == batch.motion.shape[:2] and batch.step_starts.sum() >= 1
    decoding = {"width": 2, "max_length": 6}
    module = M2LModule(dm.checkpoint_state(), net={**SMALL_NET, "step_head": True}, decoding=decoding)
    loss = module._loss(batch)
    plain = M2LModule(dm.checkpoint_state(), net=SMALL_NET, decoding=decoding)
    plain.model.load_state_dict(module.model.state_dict(), strict=False)
    assert loss.item() > plain._loss(batch).item()  # the step head's loss is added
    module.eval()
    motions = next(iter(dm.eval_dataloader("test", "motions")))
    whole = module.describe(motions.motion, motions.motion_lengths, steps="whole")
    cut = [[10]] + [[] for _ in range(len(motions) - 1)]  # the first motion cut at frame 10, the others not
    monkeypatch.setattr(segment_describe, "head_cuts", lambda *_: cut[: _[2].shape[0]])
    stepwise = module.describe(motions.motion, motions.motion_lengths)
    assert [d.text for d in stepwise[1]] == [d.text for d in whole[1]]
    first = motions.motion[0, : int(motions.motion_lengths[0]), :-1]
    pieces = module.describe_many([first[:10], first[10:]], steps="whole")
    assert stepwise[0][0].text == segment_describe.join_clauses([pieces[0][0].text, pieces[1][0].text])
    assert stepwise[0][0].log_prob == pytest.approx(pieces[0][0].log_prob + pieces[1][0].log_prob, rel=1e-4)


def test_non_finite_loss_stops_with_the_batch_index(dm: MotionLanguageDataModule):
    module = M2LModule(dm.checkpoint_state(), net=SMALL_NET)
    batch = next(iter(dm.train_dataloader()))
    batch.motion[0, 0, 0] = float("nan")
    with pytest.raises(FloatingPointError, match="non-finite training loss .* batch 7 .*motions"):
        module.training_step(batch, 7)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["luong", "bahdanau"])
def test_trains_a_few_batches_with_attention_and_reloads(dm: MotionLanguageDataModule, tmp_path: Path, kind: str):
    net = {**SMALL_NET, "attention": True, "attention_kind": kind}
    module = M2LModule(dm.checkpoint_state(), net=net, decoding={"width": 3, "max_length": 6})
    before = [p.detach().clone() for p in module.model.decoder.attention.parameters()]
    trainer = L.Trainer(max_epochs=1, limit_train_batches=3, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    assert torch.isfinite(trainer.callback_metrics["val/loss"])
    assert any(not torch.equal(a, b) for a, b in zip(before, module.model.decoder.attention.parameters()))
    trainer.save_checkpoint(tmp_path / "attention.ckpt")
    loaded = M2LModule.load_from_checkpoint(tmp_path / "attention.ckpt", weights_only=True).eval()
    assert loaded.model.cfg.attention and loaded.model.cfg.attention_kind == kind
    batch = next(iter(dm.eval_dataloader("test", "motions")))
    module.eval()
    assert module.describe(batch.motion, batch.motion_lengths) == loaded.describe(batch.motion, batch.motion_lengths)
    # the attention map of one motion: a row per written word, summing to one over the motion's steps
    n = int(batch.motion_lengths[0])
    result = attention_map(loaded, batch.motion[0, :n])
    assert result["weights"].shape == (len(result["words"]), n) and result["words"][-1] == "<eos>"
    assert np.allclose(result["weights"].sum(1), 1.0, atol=1e-5)
    assert " ".join(result["words"][:-1]) == result["description"]
    out = tmp_path / "map.png"
    assert main(["analyze", "attention", str(tmp_path / "attention.ckpt"), str(REAL_MMM), "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
    motion_id = batch.motion_ids[0]
    assert main(["analyze", "attention", str(tmp_path / "attention.ckpt"), motion_id, "--out", str(out)]) == 0
    assert main(["analyze", "attention", str(tmp_path / "attention.ckpt"), "99999"]) == 2


def test_the_describer_reads_its_words_through_pretrained_vectors(dm: MotionLanguageDataModule, tmp_path: Path):
    from m2l_l2m.models.word_embedding import PretrainedWordEmbedding

    net = {**SMALL_NET, "word_vectors": "glove-6b-50d", "word_vectors_mode": "hybrid", "word_vectors_limit": 60_000}
    module = M2LModule(dm.checkpoint_state(), net=net, decoding={"width": 2, "max_length": 6})
    # the describer writes the training words: its vocabulary is not extended by the vectors' words
    assert module.vocab.words == dm.corpus.vocab.words and module.model.decoder.output.out_features == len(dm.vocab)
    embedding = module.model.decoder.embedding
    assert isinstance(embedding, PretrainedWordEmbedding) and embedding.vocab_size == len(dm.vocab)
    walks = dm.vocab.index["walks"]
    assert bool(embedding.has_vector[walks]) and not bool(embedding.has_vector[0])  # PAD has no vector
    trainer = L.Trainer(max_epochs=1, limit_train_batches=3, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    trainer.save_checkpoint(tmp_path / "m.ckpt")
    loaded = M2LModule.load_from_checkpoint(tmp_path / "m.ckpt").eval()
    module.eval()
    batch = next(iter(dm.eval_dataloader("val", "motions")))
    ours = module.describe(batch.motion, batch.motion_lengths)
    theirs = loaded.describe(batch.motion, batch.motion_lengths)
    assert [d.text for d in ours[0]] == [d.text for d in theirs[0]]
    with pytest.raises(ValueError, match="word table"):
        MotionToLanguage(M2LConfig(vocab_size=9, word_vectors="glove-6b-50d"))
