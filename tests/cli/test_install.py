"""A non-editable install (``pip install .``) carries its Hydra configs: m2l-train runs from another
folder. The wheel goes into a folder of its own (``pip install --target``) that shadows this
environment's editable install, whose dependencies it borrows, so nothing is downloaded."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_an_installed_wheel_trains_the_smoke_experiment_from_another_folder(tmp_path: Path):
    target = tmp_path / "installed"
    pip = [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "-q", "--target", str(target)]
    subprocess.run([*pip, str(ROOT)], check=True, capture_output=True)
    assert (target / "m2l_l2m" / "conf" / "train.yaml").is_file() and not (target / "m2l_l2m" / "conf").is_symlink()
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "M2L_CONFIG_DIR"}
    env |= {"PYTHONPATH": str(target), "WANDB_MODE": "offline"}
    where = subprocess.run([sys.executable, "-c", "import m2l_l2m; print(m2l_l2m.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert where.startswith(str(target))  # the installed copy, not the repository's source
    result = subprocess.run([sys.executable, "-m", "m2l_l2m.cli.train", "experiment=smoke", "callbacks.tsne=null",
                             "callbacks.generated_motions=null", "hydra.run.dir=run"],
                            cwd=work, env=env, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    assert (work / "run" / "checkpoints" / "last.ckpt").is_file()
