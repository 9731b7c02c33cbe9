"""Figures of several seeds in one table: each figure's mean, range and per-seed values, from the
``m2l-eval`` results of ``make train`` run folders (one per seed; ``make seeds`` writes them).
A target counts when it holds on each seed, so the table shows the worst seed beside the mean."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from m2l_l2m.errors import UsageError

Figure = Callable[[dict[str, Any]], float | None]


def _get(*keys: str | int) -> Figure:
    """A figure read at ``keys`` of a results dict (None where any key is missing or the value is)."""

    def read(results: dict[str, Any]) -> float | None:
        value: Any = results
        for key in keys:
            try:
                value = value[key]
            except (KeyError, IndexError, TypeError):
                return None
        return None if value is None else float(value)

    return read


def _nearest_ratio(results: dict[str, Any]) -> float | None:
    bleu, nearest = _get("bleu", "test", 0)(results), _get("baselines", "test", "nearest_neighbour")(results)
    return None if bleu is None or not nearest else bleu / nearest


# (stage folder, label, figure, percent?): the describers' and the generators' figures of the test split
ROWS: tuple[tuple[str, str, Figure, bool], ...] = (
    ("m2l_root", "describer: kind (one action)", _get("semantic_accuracy", "test", "kind"), True),
    ("m2l_root", "describer: side", _get("semantic_accuracy", "test", "side"), True),
    ("m2l_root", "describer: direction", _get("semantic_accuracy", "test", "direction"), True),
    ("m2l_root", "describer: BLEU-4 / nearest neighbour", _nearest_ratio, False),
    ("m2l_root", "describer: steps in order, seen orders", _get("step_accuracy", "test", "seen", "in_order"), True),
    ("m2l_root", "describer: steps in order, held-out orders", _get("step_accuracy", "test", "held_out", "in_order"),
     True),
    ("l2m_tokens", "token model: judge, rank 1", _get("kind_fidelity", "test", "rank1"), True),
    ("l2m_tokens", "token model: round trip kind", _get("semantic_accuracy", "test", "kind"), True),
    ("l2m_tokens", "token model: steps in order, seen orders", _get("step_generation", "test", "seen", "generated"),
     True),
    ("l2m_tokens", "token model: steps in order, held-out orders",
     _get("step_generation", "test", "held_out", "generated"), True),
    ("l2m_tokens", "token model: jerk at boundaries, peak",
     _get("step_generation", "test", "transitions", "generated", "peak"), False),
    ("l2m_tokens", "recordings: steps in order, seen orders (the step reader)",
     _get("step_generation", "test", "seen", "recorded"), True),
    ("l2m_tokens", "recordings: steps in order, held-out orders",
     _get("step_generation", "test", "held_out", "recorded"), True),
    ("l2m_tokens", "recordings: jerk at boundaries, peak",
     _get("step_generation", "test", "transitions", "recorded", "peak"), False),
    ("l2m", "mixture model: judge, rank 1", _get("kind_fidelity", "test", "rank1"), True),
    ("l2m", "mixture model: steps in order, seen orders", _get("step_generation", "test", "seen", "generated"), True),
    ("l2m", "mixture model: steps in order, held-out orders",
     _get("step_generation", "test", "held_out", "generated"), True),
)  # fmt: skip


def load_run(folder: str | Path) -> dict[str, dict[str, Any]]:
    """``{stage: results}`` of a ``make train`` folder's evaluations (``<stage>/eval/results.json``).

    :raises UsageError: for a folder with no evaluation at all.
    """
    folder = Path(folder)
    found = {p.parent.parent.name: json.loads(p.read_text()) for p in sorted(folder.glob("*/eval/results.json"))}
    if not found:
        raise UsageError(f"{folder} holds no <stage>/eval/results.json: is it a finished `make train` folder?")
    return found


def seeds_markdown(runs: Sequence[tuple[str, dict[str, dict[str, Any]]]]) -> str:
    """One table: a row per figure of :data:`ROWS` measured in any run, its mean, its range
    (min - max) and each run's value, a column per (name, :func:`load_run`) pair."""
    names = [name for name, _ in runs]
    out = ["| figure (test split) | mean | range | " + " | ".join(names) + " |",
           "|---|---:|---:|" + "---:|" * len(names)]  # fmt: skip
    for stage, label, figure, percent in ROWS:
        values = [figure(run[stage]) if stage in run else None for _, run in runs]
        real = [v for v in values if v is not None]
        if not real:
            continue
        show = (lambda v: f"{100 * v:.1f} %") if percent else (lambda v: f"{v:.2f}")
        cells = [show(v) if v is not None else "-" for v in values]
        spread = f"{show(min(real))} - {show(max(real))}"
        out.append(f"| {label} | {show(float(np.mean(real)))} | {spread} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"
