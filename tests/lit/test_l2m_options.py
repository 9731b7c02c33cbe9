"""Every language-to-motion remedy trains a few batches on the tiny corpus, checkpoints and generates."""

from pathlib import Path

import lightning as L
import pytest
import torch

from m2l_l2m.data.datamodule import MotionLanguageDataModule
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
        {"net": {"prenet": [16, 16], "prenet_dropout": 0.5}},
        {"net": {"prenet_dropout": 0.5, "prenet_dropout_at_inference": False}},
        {"net": {"input_noise": 0.2}},
        {"scheduled_sampling": 0.5},
        {"loss": "exact", "generation": {**GENERATION, "temperature": 0.7, "length_normalised": True}},
        {
            "net": {"duration_head": True, "progress_input": True, "reduction": 2},
            "generation": {**GENERATION, "end": "duration"},
            "scheduled_sampling": 0.2,
        },
        {"generation": {**GENERATION, "end": "flag_per_hypothesis"}},
        {
            "net": {"reduction": 2, "duration_head": True, "progress_input": True},
            "scheduled_sampling": 0.5,
            "scheduled_sampling_mode": "sequential",
            "generation": {**GENERATION, "end": "duration"},
        },
        {
            "net": {"feed_previous": False, "duration_head": True, "progress_input": True},
            "generation": {**GENERATION, "end": "duration", "temperature": 0.3},
        },
        {"net": {"attention": True}, "scheduled_sampling": 0.5, "scheduled_sampling_mode": "sequential"},
        {
            "net": {
                "attention": True,
                "attention_kind": "bahdanau",
                "feed_previous": False,
                "duration_head": True,
                "progress_input": True,
                "reduction": 2,
            },
            "scheduled_sampling": 0.3,
            "generation": {**GENERATION, "end": "duration"},
        },
        {
            "net": {
                "latent_size": 4,
                "latent_units": 8,
                "feed_previous": False,
                "duration_head": True,
                "progress_input": True,
                "reduction": 2,
            },
            "scheduled_sampling": 0.3,
            "scheduled_sampling_mode": "sequential",
            "generation": {**GENERATION, "end": "duration"},
        },
        {
            "net": {
                "context_to_head": True,
                "feed_previous": False,
                "duration_head": True,
                "progress_input": True,
                "reduction": 2,
            },
            "generation": {**GENERATION, "end": "duration"},
        },
    ],
    ids=[
        "reduction",
        "prenet",
        "dropout_train_only",
        "input_noise",
        "scheduled_sampling",
        "exact_temperature",
        "duration_progress",
        "flag_per_hypothesis",
        "sequential_sampling",
        "no_feedback",
        "attention_luong_sequential",
        "attention_bahdanau_no_feedback",
        "latent_sequential",
        "context_to_head",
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


def test_scheduled_sampling_replaces_only_joints_of_real_steps(dm: MotionLanguageDataModule):
    module = L2MModule(dm.checkpoint_state(), net=SMALL_NET, scheduled_sampling=1.0).train()
    batch = next(iter(dm.train_dataloader()))
    lengths = batch.motion_lengths
    context = module.model.encode(batch.words, batch.word_lengths)
    inputs = module._scheduled_inputs(context, batch.motion, lengths)
    teacher = module.model.teacher_inputs(batch.motion)
    assert inputs.shape == teacher.shape
    assert torch.equal(inputs[:, 0], teacher[:, 0])  # the start vector of ones
    assert torch.equal(inputs[..., -1], teacher[..., -1])  # flags stay the true ones
    short = int(lengths.argmin())
    n = int(lengths[short])
    assert not torch.equal(inputs[short, 1 : n + 1, :-1], teacher[short, 1 : n + 1, :-1])  # all replaced
    assert torch.equal(inputs[short, n + 1 :], teacher[short, n + 1 :])  # padding untouched
    assert L2MModule(dm.checkpoint_state(), net=SMALL_NET)._scheduled_inputs(context, batch.motion, lengths) is None
    with pytest.raises(ValueError, match="scheduled_sampling must be in"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, scheduled_sampling=1.5)
    with pytest.raises(ValueError, match="scheduled_sampling_mode must be"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, scheduled_sampling_mode="sometimes")


def test_sequential_sampling_with_teacher_inputs_equals_teacher_forcing(dm: MotionLanguageDataModule):
    """With no step replaced, the step-by-step pass is the teacher-forced pass (dropout off)."""
    net = {**SMALL_NET, "dropout": 0.0, "duration_head": True, "progress_input": True, "reduction": 2}
    module = L2MModule(dm.checkpoint_state(), net=net, scheduled_sampling=1e-9, scheduled_sampling_mode="sequential")
    batch = next(iter(dm.train_dataloader()))
    from m2l_l2m.models.steps import frames_to_steps

    motion, lengths = frames_to_steps(batch.motion, batch.motion_lengths, 2)
    context = module.model.encode(batch.words, batch.word_lengths)
    stepped = module._sequential_sampling(context, motion, lengths)
    forced = module.model.decode(context, motion, None, lengths)
    torch.testing.assert_close(stepped.means, forced.means, atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(stepped.active_logit, forced.active_logit, atol=1e-4, rtol=1e-4)


def test_a_latent_model_adds_the_kl_to_the_validation_loss_and_draws_one_latent_per_sentence(
    dm: MotionLanguageDataModule, tmp_path: Path
):
    net = {**SMALL_NET, "latent_size": 3, "latent_units": 8}
    module = L2MModule(dm.checkpoint_state(), net=net, generation=GENERATION, kl_weight=0.5)
    trainer = L.Trainer(max_epochs=1, limit_train_batches=2, limit_val_batches=2, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False, default_root_dir=tmp_path)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    metrics = trainer.callback_metrics
    assert float(metrics["val/kl"]) > 0 and torch.isfinite(metrics["train/kl_epoch"])
    assert float(metrics["val/loss"]) == pytest.approx(
        float(metrics["val/joint_loss"] + metrics["val/flag_loss"] + metrics["val/kl"]), rel=1e-5
    )
    batch = next(iter(dm.eval_dataloader("test", "annotations")))
    drawn = module.generate(batch.words, batch.word_lengths, seed=3)
    again = module.generate(batch.words, batch.word_lengths, seed=3)
    mean = module.generate(batch.words, batch.word_lengths, seed=3, latent_scale=0.0)
    assert torch.equal(drawn.frames, again.frames)  # seeded, the latent's draw included
    assert not torch.equal(drawn.frames, mean.frames)  # the draw changes the motion
    # the diagnostics' teacher forcing reads z at the prior's mean, as generation at latent_scale 0
    from m2l_l2m.analysis.generation import teacher_forced

    model = module.model.eval()
    args = (batch.words, batch.word_lengths, batch.motion, batch.motion_lengths)
    own = teacher_forced(model, *args)["log_likelihood"]
    encoding = model.encode(batch.words, batch.word_lengths)
    shifted = model.with_latent(encoding, model.latent_prior(encoding.context).mean + 1.0)
    assert own.shape == (len(batch),) and bool(torch.isfinite(own).all())
    assert not torch.allclose(own, teacher_forced(model, *args, encoding=shifted)["log_likelihood"])


def test_the_latent_needs_a_model_with_one_and_sane_sizes(dm: MotionLanguageDataModule):
    plain = L2MModule(dm.checkpoint_state(), net=SMALL_NET).model
    with pytest.raises(ValueError, match="no latent"):
        plain.latent_prior(torch.zeros(1, plain.cfg.context_size))
    with pytest.raises(ValueError, match="latent_size must be >= 0"):
        L2MModule(dm.checkpoint_state(), net={**SMALL_NET, "latent_size": -1})
    with pytest.raises(ValueError, match="kl_weight must be >= 0"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, kl_weight=-1.0)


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
    with pytest.raises(ValueError, match="with model.loss=surrogate"):
        L2MModule(dm.checkpoint_state(), net=SMALL_NET, loss="exact", beta_nll=0.5)
