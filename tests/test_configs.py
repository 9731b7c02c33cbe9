from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import InstantiationException
from hydra.utils import instantiate

CONF = Path(__file__).resolve().parents[1] / "conf"


def _compose(*overrides: str):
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
