"""Exact resumption: every checkpoint carries the random number generators' states, and a resumed
run puts them back where the next epoch starts, so that it draws the same dropout masks, noise and
data order as the run would have without the interruption."""

from __future__ import annotations

import random
from typing import Any

import lightning as L
import numpy as np
import torch
from lightning.pytorch.callbacks import Callback


def capture_random_state() -> dict[str, Any]:
    """The states of torch (CPU and every CUDA device), numpy and Python's ``random``, in plain types
    only (tensors, lists, numbers, strings), so that a ``weights_only`` load reads them."""
    kind, keys, position, has_gauss, cached = np.random.get_state()
    version, internal, gauss = random.getstate()
    return {
        "torch": torch.get_rng_state(),
        "cuda": [s for s in torch.cuda.get_rng_state_all()] if torch.cuda.is_available() else [],
        "numpy": {
            "kind": kind,
            "keys": [int(k) for k in keys],
            "position": int(position),
            "has_gauss": int(has_gauss),
            "cached_gaussian": float(cached),
        },  # fmt: skip
        "python": {"version": version, "internal": list(internal), "gauss": gauss},
    }


def restore_random_state(state: dict[str, Any]) -> None:
    """Put back what :func:`capture_random_state` returned."""
    torch.set_rng_state(state["torch"])
    if state.get("cuda") and torch.cuda.is_available() and len(state["cuda"]) == torch.cuda.device_count():
        torch.cuda.set_rng_state_all(state["cuda"])
    n = state["numpy"]
    np.random.set_state((n["kind"], np.asarray(n["keys"], dtype=np.uint32), n["position"], n["has_gauss"],
                         n["cached_gaussian"]))  # fmt: skip
    p = state["python"]
    random.setstate((p["version"], tuple(p["internal"]), p["gauss"]))


class RandomStateCheckpoint(Callback):
    """Saves the generators' states with each checkpoint (Lightning asks for ``state_dict`` when it
    writes one, at the end of a training epoch, after its validation) and, on resume, restores them
    at ``on_fit_start``. Why there: in an uninterrupted run the next epoch creates its loader iterator
    (the shuffle seed and the iterator's base seed are drawn from torch's generator) right after the
    checkpoint; a resumed run creates that iterator in ``FitLoop.setup_data``, after ``on_fit_start``
    and before ``on_train_epoch_start``, and runs its sanity check in between under Lightning's
    ``isolate_rng``. Restoring at ``on_fit_start`` gives the resumed epoch the same draws, in the same
    order (measured: the same val/loss to the last digit, both directions). Checkpoints without this
    state (older runs) resume as before. Under DDP the checkpoint holds rank 0's states."""

    def __init__(self) -> None:
        self._pending: dict[str, Any] | None = None

    def state_dict(self) -> dict[str, Any]:
        return capture_random_state()

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self._pending = state_dict

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._pending is not None:
            restore_random_state(self._pending)
            self._pending = None
