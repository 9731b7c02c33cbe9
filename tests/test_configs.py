import re
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import InstantiationException
from hydra.utils import instantiate

CONF = Path(__file__).resolve().parents[1] / "conf"


def _compose(*overrides: str):
    from m2l_l2m.cli.hydra_app import register_configs

    register_configs()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="train", overrides=list(overrides))


def test_default_data_is_the_small_synthetic_corpus():
    cfg = _compose()
    assert cfg.data.source == "synthetic" and cfg.data.preset == "small"
    dm = instantiate(cfg.data)
    assert dm.preset == "small" and dm.batch_size == 128 and dm.train_offsets == list(range(10))
    assert str(dm.data_root).endswith("outputs/data")


def test_data_knobs_override(tmp_path: Path):
    cfg = _compose("data.preset=tiny", "data.seed=4", "data.eval_offset=3", "data.pad_to=dataset",
                   "data.bucket_by_length=true", f"paths.output_root={tmp_path}")  # fmt: skip
    dm = instantiate(cfg.data)
    assert (dm.preset, dm.seed, dm.eval_offset, dm.pad_to, dm.bucket_by_length) == (
        "tiny",
        4,
        3,
        "dataset",
        True,
    )
    assert dm.cache_dir == f"{tmp_path}/cache"


def test_kitml_with_a_missing_path_is_a_clear_error(tmp_path: Path):
    cfg = _compose("data=kitml", f"data.path={tmp_path}/2016-10-10.zip")
    with pytest.raises(InstantiationException, match="data.path does not exist: .*2016-10-10.zip"):
        instantiate(cfg.data)


def test_kitml_path_is_required():
    from omegaconf.errors import MissingMandatoryValue

    cfg = _compose("data=kitml")
    with pytest.raises(MissingMandatoryValue, match="data.path"):
        _ = cfg.data.path


EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))


def _own_task(experiment: str) -> str | None:
    """The task an experiment sets itself (``override /task: X``), if any."""
    match = re.search(r"override /task: *(\w+)", (CONF / "experiment" / f"{experiment}.yaml").read_text())
    return match.group(1) if match else None


# experiments that set their task (or are named after one) go with it; the others with either direction
EXPERIMENT_TASKS = [
    (e, t)
    for e in EXPERIMENTS
    for t in ([_own_task(e)] if _own_task(e) else ("m2l", "l2m"))
    if not e.endswith(("_m2l", "_l2m")) or e.endswith(t)
]
SEARCHES = sorted(p.stem for p in (CONF / "hparams_search").glob("*.yaml"))


def _compose_full(*overrides: str):
    from m2l_l2m.cli.hydra_app import register_resolvers

    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="train", overrides=list(overrides), return_hydra_config=True)


@pytest.mark.parametrize(("experiment", "task"), EXPERIMENT_TASKS)
def test_every_experiment_composes_and_instantiates(experiment: str, task: str, tiny_release: Path, tmp_path: Path):
    from omegaconf import OmegaConf

    from m2l_l2m.cli.hydra_app import instantiate_group
    from m2l_l2m.data.datamodule import MotionLanguageDataModule

    cfg = _compose(f"experiment={experiment}", f"task={task}",
                   f"paths.output_root={tmp_path}", f"paths.output_dir={tmp_path}/run")  # fmt: skip
    assert cfg.task.name == task
    if cfg.data.source == "kitml":
        OmegaConf.update(cfg, "data.path", str(tiny_release))
    assert isinstance(instantiate(cfg.data), MotionLanguageDataModule)
    # the experiment's motion columns (the tokenizer's root gate needs the root block)
    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None,
                                  root_features=bool(cfg.data.get("root_features", False)))  # fmt: skip
    dm.setup()
    if task == "l2m_tokens":  # needs a trained tokenizer: tests/lit/test_tokens.py trains one and this experiment
        assert OmegaConf.is_missing(cfg.model, "tokenizer_ckpt") and cfg.model.token_noise == 0.2
    else:
        no_roundtrip = {"roundtrip_m2l_ckpt": None} if task == "l2m" else {}
        module = instantiate(cfg.model, data_state=dm.checkpoint_state(), **no_roundtrip)
        assert module.task == task
    callbacks = instantiate_group(cfg.callbacks)
    loggers = instantiate_group(cfg.logger)
    trainer = instantiate(cfg.trainer, callbacks=callbacks, logger=loggers or False)
    assert trainer.max_epochs == cfg.trainer.max_epochs


@pytest.mark.parametrize("search", SEARCHES)
@pytest.mark.parametrize("task", ["m2l", "l2m"])
def test_every_search_sweeps_keys_that_exist_for_its_task(search: str, task: str):
    from omegaconf import OmegaConf

    cfg = _compose_full(f"hparams_search={search}", f"experiment=synthetic_{task}")
    params = cfg.hydra.sweeper.params
    assert cfg.hydra.mode.name == "MULTIRUN" and len(params) >= 9
    for key in params:
        assert OmegaConf.select(cfg, key, default="<absent>") != "<absent>", f"{search} sweeps {key}, not in the config"
    assert ("model.net.components" in params) == (task == "l2m")


def test_paper_grid_sweeps_the_chosen_axes_and_keeps_the_experiments_values():
    cfg = _compose_full("hparams_search=paper_grid", "experiment=synthetic_l2m")
    params = cfg.hydra.sweeper.params
    assert (params["model.net.dropout"], params["model.optim.lr"]) == ("0.0,0.1,0.2", "0.0003,0.001,0.003")
    assert params["model.net.decoder_units"] == "128"  # the experiment's 2 x 128, not the paper's 400
    assert params["trainer.gradient_clip_val"] == "25"
    more = _compose_full("hparams_search=paper_grid", "experiment=synthetic_m2l", "grid.axes=[decoder_units]",
                         "grid.decoder_units=[32,64]")  # fmt: skip
    assert (more.hydra.sweeper.params["model.net.decoder_units"], more.hydra.sweeper.params["model.net.dropout"]) == (
        "32,64", "0.4")  # fmt: skip
    assert _compose_full("hparams_search=paper_grid", "grid.axes=all").hydra.sweeper.params[
        "trainer.gradient_clip_val"] == "null,25"  # fmt: skip


def test_optuna_direction_follows_the_metric():
    assert _compose_full("hparams_search=optuna", "task=m2l").hydra.sweeper.direction == "maximize"
    assert _compose_full("hparams_search=optuna", "task=l2m").hydra.sweeper.direction == "minimize"
    cfg = _compose_full("hparams_search=optuna", "task=m2l", "optimized_metric=val/loss")
    assert cfg.hydra.sweeper.direction == "minimize"
    assert cfg.hydra.sweeper.sampler._target_ == "optuna.samplers.TPESampler"


def test_launchers_compose_with_their_defaults():
    slurm = _compose_full("hydra/launcher=slurm").hydra.launcher
    assert slurm._target_.endswith("SlurmLauncher")
    assert (slurm.gpus_per_node, slurm.tasks_per_node, slurm.timeout_min, slurm.nodes) == (1, 1, 720, 1)
    assert _compose_full("hydra/launcher=submitit_local").hydra.launcher._target_.endswith("LocalLauncher")
    assert _compose_full("hydra/launcher=joblib").hydra.launcher._target_.endswith("JoblibLauncher")


@pytest.mark.parametrize("name", ["default", "cpu", "ddp_sim"])
def test_cpu_trainers_instantiate(name: str, tmp_path: Path):
    from lightning.pytorch.strategies import DDPStrategy

    cfg = _compose(f"trainer={name}", f"paths.output_dir={tmp_path}")
    trainer = instantiate(cfg.trainer, logger=False)
    assert trainer.num_devices == (2 if name == "ddp_sim" else 1)
    assert isinstance(trainer.strategy, DDPStrategy) == (name == "ddp_sim")


@pytest.mark.parametrize(("name", "strategy"), [("gpu", None), ("ddp", "ddp"), ("ddp_spawn_gpu", "ddp_spawn")])
def test_gpu_trainers_compose(name: str, strategy: str | None):
    cfg = _compose(f"trainer={name}")
    assert cfg.trainer.accelerator == "gpu" and cfg.trainer.get("strategy") == strategy
    assert cfg.trainer.use_distributed_sampler is False  # the DataModule shards its own loaders


def test_the_model_and_callback_groups_read_no_other_group():
    """A group composes on its own: the round trip's settings reach the modules through m2l-train,
    not through interpolations of the ``roundtrip`` group inside the model or callback groups."""
    offenders = [str(p.relative_to(CONF)) for group in ("model", "callbacks") for p in (CONF / group).glob("*.yaml")
                 if "${roundtrip." in p.read_text()]  # fmt: skip
    assert not offenders
