"""What the evaluations share: the device, the checkpoint's data, its vocabulary check, progress
and the output files."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import torch

from m2l_l2m.checkpoints import CheckpointError
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.jsonfile import write_json
from m2l_l2m.lit.loading import load_module


def device_for(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def load_m2l(path: str | Path, device: torch.device):  # noqa: ANN201 - M2LModule, imported lazily
    return load_module(path, "m2l", device)


def datamodule_for(data_config: dict[str, Any], overrides: dict[str, Any], batch_size: int) -> MotionLanguageDataModule:
    """The checkpoint's data config with the non-null overrides applied, set up."""
    config = {**data_config, **{k: v for k, v in overrides.items() if v is not None}, "eval_batch_size": batch_size}
    dm = MotionLanguageDataModule(**config)
    dm.prepare_data()
    dm.setup()
    return dm


def check_vocabulary(checkpoint_words: list[str], data_words: list[str], path: str) -> None:
    if checkpoint_words == data_words:
        return
    first = next((i for i, (a, b) in enumerate(zip(checkpoint_words, data_words)) if a != b), None)
    where = f"first difference at id {first}: {checkpoint_words[first]!r} vs {data_words[first]!r}" if first else ""
    raise CheckpointError(
        f"the data's vocabulary ({len(data_words)} words) does not match checkpoint {path} "
        f"({len(checkpoint_words)} words){'; ' + where if where else ''}: "
        "evaluate with the data config it was trained on"
    )


def progress_over(iterable, description: str):  # noqa: ANN001, ANN202
    from rich.progress import track

    return track(iterable, description=description, transient=True, disable=not sys.stderr.isatty())


def write_outputs(out_dir: Path, results: dict[str, Any], markdown: str, listing: str, lines: list[str]) -> None:
    """results.json, results.md and the per-item listing (one JSON object a line)."""
    (out_dir / listing).write_text("\n".join(lines) + "\n")
    write_json(out_dir / "results.json", results)
    (out_dir / "results.md").write_text(markdown)
