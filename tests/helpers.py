"""Test helpers: the real MMM fixtures and writers of small releases in the KIT-ML layout."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import tool_fork

FIXTURES = Path(__file__).parent / "fixtures"
REAL_MMM = FIXTURES / "00001_mmm.xml"
MMM_40_JOINTS = FIXTURES / "test_mmm_40joints.xml"


def write_record(folder: Path, motion_id: str, mmm_source: Path | str, annotations: list[str]) -> None:
    """One record in the release layout: the MMM file (copied or given as text), annotations, meta."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{motion_id}_mmm.xml"
    if isinstance(mmm_source, Path):
        shutil.copyfile(mmm_source, target)
    else:
        target.write_text(mmm_source)
    (folder / f"{motion_id}_annotations.json").write_text(json.dumps(annotations))
    meta = {
        "motion_annotation_tool": {"id": int(motion_id), "annotation_ids": list(range(len(annotations)))},
        "source": {
            "institution": {"name": "Karlsruhe Institute of Technology", "identifier": "kit"},
            "database": {"identifier": "kit", "motion_id": 18, "motion_file_id": 42},
        },
        "nb_annotations": len(annotations),
        "annotation_perplexities": [3.0] * len(annotations),
    }
    (folder / f"{motion_id}_meta.json").write_text(json.dumps(meta))


def zip_folder(folder: Path, zip_path: Path, top: str = "2016-10-10") -> Path:
    with zipfile.ZipFile(zip_path, "w") as z:
        for p in sorted(folder.iterdir()):
            z.write(p, f"{top}/{p.name}")
    return zip_path


# m2l-train overrides for tests whose subject is the machinery around a training run (launchers, sweeps,
# precision), not the model: a small network of either direction, two batches an epoch (a smoke job
# trains in about a second instead of five)
SMALL_NET = ["model.net.encoder_layers=1", "model.net.encoder_units=16", "model.net.decoder_layers=1",
             "model.net.decoder_units=32", "model.net.embedding_size=16", "data.batch_size=16",
             "trainer.limit_train_batches=2"]  # fmt: skip

BIN = Path(sys.executable).parent  # the environment's console scripts (m2l, m2l-train, m2l-eval)


def run_tool(tool: str, *args: str, check: bool = True, forked: bool = True) -> subprocess.CompletedProcess:
    """Run one of the package's console scripts as a user would, wandb offline: forked from a process
    that imported it once (:mod:`tool_fork`), or a plain subprocess with ``forked=False``."""
    env = {**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true", "WANDB_DISABLE_GIT": "true"}
    if forked and tool_fork.enabled():
        result = tool_fork.run_forked(tool, list(args), env)
    else:
        result = subprocess.run([str(BIN / tool), *args], capture_output=True, text=True, env=env)
    if check and result.returncode != 0:
        raise AssertionError(f"{tool} failed ({result.returncode}):\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def start_tool(tool: str, *args: str, forked: bool = True):  # noqa: ANN201
    """Start a console script in the background, wandb offline: a :class:`tool_fork.ForkedRun`, or a
    ``subprocess.Popen`` (stdout discarded, stderr piped) with ``forked=False``."""
    env = {**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true", "WANDB_DISABLE_GIT": "true"}
    if forked and tool_fork.enabled():
        return tool_fork.ForkedRun(tool, list(args), env)
    return subprocess.Popen([str(BIN / tool), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=env)  # fmt: skip


def assert_sampled_beams_agree(a, b) -> None:  # noqa: ANN001
    """Two sampling beam results (batched and per example) agree: the same lengths, scores within
    float noise, and the same frames over the steps both have."""
    import torch

    assert torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-4, rtol=1e-5)
    steps = min(a.frames.shape[2], b.frames.shape[2])
    torch.testing.assert_close(a.frames[:, :, :steps], b.frames[:, :, :steps], atol=1e-5, rtol=1e-5)


def assert_steps_follow_teacher_forcing(model, words, lengths, motion, full, steps: int, rtol: float) -> None:  # noqa: ANN001
    """Decoding step by step from the recorded previous frames gives the teacher-forced means
    ``full`` (of ``model(words, lengths, motion)``) for the first ``steps`` steps."""
    import torch

    state = model.initial_state(words, lengths)
    frame = model.start_frames(motion.shape[0], motion.device)
    for t in range(steps):
        params, state = model.decoder.step(frame, state)
        torch.testing.assert_close(params.means, full.means[:, t], atol=1e-5, rtol=rtol)
        frame = motion[:, t]


def held_ramp(still_spans: list[tuple[int, int]], frames: int = 20):  # noqa: ANN201
    """numpy [frames, 1]: rising by 1 a frame except inside the given spans, where it holds."""
    import numpy as np

    step = np.ones(frames)
    for a, b in still_spans:
        step[a:b] = 0.0
    return np.cumsum(step)[:, None]
