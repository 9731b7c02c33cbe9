"""Every language-to-motion remedy trains a few batches on the tiny corpus, checkpoints and generates."""

from pathlib import Path

import lightning as L
import pytest
import torch

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.errors import ConfigError
from m2l_l2m.lit.l2m_module import L2MModule

SMALL_NET = {"encoder_units": 8, "embedding_size": 8, "decoder_layers": 2, "decoder_units": 16, "components": 3}
GENERATION = {"width": 2, "samples": 2, "max_length": 12}


@pytest.fixture(scope="module")
def dm(tiny_release: Path) -> MotionLanguageDataModule:
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=8,
                                      train_offsets=[0])  # fmt: skip
    module.setup()
    return module


@pytest.mark.parametrize(
    "options",
    [
        {"net": {"reduction": 3}},
        {"generation": {**GENERATION, "temperature": 0.7, "length_normalised": True}},
        {
            "net": {"duration_head": True, "progress_input": True, "reduction": 2},
            "generation": {**GENERATION, "end": "duration", "shared_noise": True, "sigma_scale": 0.5},
        },
        {"generation": {**GENERATION, "end": "flag_per_hypothesis"}},
        {
            "net": {"feed_previous": False, "duration_head": True, "progress_input": True},
            "generation": {**GENERATION, "end": "duration", "temperature": 0.3},
        },
        {"beta_nll": 0.5},
    ],
    ids=[
        "reduction",
        "temperature_length_normalised",
        "duration_progress",
        "flag_per_hypothesis",
        "no_feedback",
        "beta_nll",
    ],
)
def test_each_remedy_trains_checkpoints_and_generates(dm: MotionLanguageDataModule, tmp_path: Path, options):
    net = {**SMALL_NET, **options.get("net", {})}
    rest = {"generation": GENERATION, **{k: v for k, v in options.items() if k != "net"}}
    module = L2MModule(dm.checkpoint_state(), net=net, **rest)
    trainer = L.Trainer(max_epochs=1, limit_train_batches=3, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    assert torch.isfinite(trainer.callback_metrics["train/loss_epoch"])
    assert torch.isfinite(trainer.callback_metrics["val/loss"])
    trainer.save_checkpoint(tmp_path / "m.ckpt")
    loaded = L2MModule.load_from_checkpoint(tmp_path / "m.ckpt", roundtrip_m2l_ckpt=None)
    batch = next(iter(dm.eval_dataloader("test", "annotations")))
    a = module.generate(batch.words, batch.word_lengths)
    b = loaded.generate(batch.words, batch.word_lengths)
    assert torch.equal(a.frames, b.frames) and torch.equal(a.lengths, b.lengths)
    assert (a.lengths % module.model.cfg.reduction == 0).all()


def test_retired_options_load_at_their_neutral_value_and_are_refused_otherwise(dm: MotionLanguageDataModule):
    """Checkpoints written before the retirement hold every retired option at the value at which it
    did nothing: they load, and generate as a model built without them."""
    torch.manual_seed(0)
    old = L2MModule(dm.checkpoint_state(), net={**SMALL_NET, "prenet": [], "input_noise": 0.0, "latent_size": 0,
                                                "attention": False, "compile": False, "context_to_head": False},
                    generation={**GENERATION, "latent_scale": 1.0}, loss="surrogate", scheduled_sampling=0.0,
                    scheduled_sampling_mode="parallel", kl_weight=1.0)  # fmt: skip
    torch.manual_seed(0)
    new = L2MModule(dm.checkpoint_state(), net=SMALL_NET, generation=GENERATION)
    batch = next(iter(dm.eval_dataloader("test", "annotations")))
    assert torch.equal(old.generate(batch.words, batch.word_lengths).frames,
                       new.generate(batch.words, batch.word_lengths).frames)  # fmt: skip
    for options, message in [
        (
            {"net": {**SMALL_NET, "prenet": [16]}},
            r"model.net.prenet=\[16\] is retired .* the last commit that has it is f6cd456",
        ),
        ({"net": {**SMALL_NET, "latent_size": 4}}, "model.net.latent_size=4 is retired"),
        ({"net": SMALL_NET, "scheduled_sampling": 0.5}, "model.scheduled_sampling=0.5 is retired"),
        ({"net": SMALL_NET, "loss": "exact"}, "model.loss='exact' is retired"),
        ({"net": SMALL_NET, "generation": {"latent_scale": 0.0}}, "model.generation.latent_scale=0.0 is retired"),
    ]:
        with pytest.raises(ValueError, match=message):
            L2MModule(dm.checkpoint_state(), **options)
    with pytest.raises(TypeError, match="unknown language-to-motion option"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, shceduled_sampling=0.1)


def test_beta_nll_changes_the_training_loss_only(dm: MotionLanguageDataModule):
    torch.manual_seed(0)
    plain = L2MModule(dm.checkpoint_state(), net=SMALL_NET)
    beta = L2MModule(dm.checkpoint_state(), net=SMALL_NET, beta_nll=0.5)
    beta.model.load_state_dict(plain.model.state_dict())
    batch = next(iter(dm.train_dataloader()))
    for module in (plain, beta):
        module.eval()  # no dropout: the two differ only by the loss
    torch.testing.assert_close(plain._losses(batch)[0], beta._losses(batch)[0])  # validation: the paper's loss
    beta.training = plain.training = True  # the loss's mode only (dropout stays off: the modules' children)
    assert not torch.allclose(plain._losses(batch)[0], beta._losses(batch)[0])
    with pytest.raises(ValueError, match="beta_nll must be in"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, beta_nll=1.5)


@pytest.mark.parametrize("mode", ["frozen", "fine_tuned"])
def test_word_vectors_train_checkpoint_and_read_words_the_corpus_never_wrote(
    dm: MotionLanguageDataModule, tmp_path: Path, mode: str
):
    net = {**SMALL_NET, "word_vectors": "glove-6b-50d", "word_vectors_mode": mode, "word_vectors_limit": 60_000}
    module = L2MModule(dm.checkpoint_state(), net=net, generation=GENERATION)
    corpus_words = dm.corpus.vocab.words
    assert module.vocab.words[: len(corpus_words)] == corpus_words and module.trained_words == len(corpus_words)
    assert "strolls" not in dm.corpus.vocab and module.vocab.encode(["strolls"], add_sos_eos=False) != [3]
    assert module.word_reading(["a", "person", "strolls", "zorblat", "strolls"]) == (["strolls"], ["zorblat"])
    trainer = L.Trainer(max_epochs=1, limit_train_batches=3, limit_val_batches=1, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    trainer.save_checkpoint(tmp_path / "m.ckpt")
    assert (tmp_path / "m.ckpt").stat().st_size < 2_000_000  # the vectors are rebuilt, not saved
    loaded = L2MModule.load_from_checkpoint(tmp_path / "m.ckpt", roundtrip_m2l_ckpt=None)
    assert loaded.vocab == module.vocab
    words = torch.tensor([loaded.vocab.encode(["a", "person", "strolls", "forward"])])
    torch.manual_seed(0)
    a = module.generate(words, torch.tensor([6]))
    torch.manual_seed(0)
    b = loaded.generate(words, torch.tensor([6]))
    assert torch.equal(a.frames, b.frames)


def test_a_word_lexicon_reads_unknown_words_as_training_words_and_stays_with_the_checkpoint(
    dm: MotionLanguageDataModule,
):
    module = L2MModule(dm.checkpoint_state(), net=SMALL_NET, generation=GENERATION, word_lexicon="wordnet")
    assert "strolls" not in dm.corpus.vocab and "walks" in dm.corpus.vocab
    assert module.vocab.encode(["strolls"]) == module.vocab.encode(["walks"])
    assert module.lexicon_reading(["a", "person", "strolls", "zorblat"]) == {"strolls": "walks"}
    assert module.word_reading(["a", "person", "strolls", "zorblat"]) == ([], ["zorblat"])
    loaded = L2MModule(**module.hparams)  # what load_from_checkpoint builds from the checkpoint
    assert loaded.hparams["word_lexicon"] == "wordnet" and loaded.lexicon_reading(["strolls"]) == {"strolls": "walks"}
    loaded.use_word_lexicon(None)  # a trained model may read without it, or be given one, afterwards
    assert loaded.vocab.encode(["strolls"], add_sos_eos=False) == [3] and loaded.lexicon_reading(["strolls"]) == {}
    loaded.use_word_lexicon("wordnet")
    assert loaded.lexicon_reading(["strolls"]) == {"strolls": "walks"}
    loaded.use_word_lexicon("none")  # the command lines' word for None
    assert loaded.lexicon_reading(["strolls"]) == {}
    with pytest.raises(ConfigError, match="word_lexicon must be one of"):
        loaded.use_word_lexicon("thesaurus")
