"""The context probe: is a side or direction linearly readable from held-out context vectors?"""

import json
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.analysis.context_probe import probe_markdown, probe_words
from m2l_l2m.cli.main import main


def _contexts(rng: np.random.Generator, n: int, readable: bool) -> tuple[np.ndarray, list[dict]]:
    """Turns whose direction is coordinate 0's sign (readable) or not in the vectors at all."""
    directions = ["left" if i % 2 else "right" for i in range(n)]
    x = rng.normal(size=(n, 4))
    if readable:
        x[:, 0] = np.where(np.array(directions) == "left", 2.0, -2.0) + 0.3 * rng.normal(size=n)
    return x, [{"kind": "turn", "side": None, "direction": d} for d in directions]


def test_a_readable_direction_scores_high_and_an_absent_one_near_chance():
    rng = np.random.default_rng(0)
    readable = probe_words(_contexts(rng, 60, True), _contexts(rng, 40, True))
    assert list(readable) == ["turn", "all kinds"]
    turn = readable["turn"]["left/right (direction)"]
    assert turn["held_out"] == 1.0 and turn["examples"] == [60, 40] and turn["attribute"] == "direction"
    absent = probe_words(_contexts(rng, 60, False), _contexts(rng, 400, False))
    assert abs(absent["turn"]["left/right (direction)"]["held_out"] - 0.5) < 0.1
    assert "| turn | left/right (direction) | 60 / 40 | 1.00 |" in probe_markdown(readable)


def test_too_few_examples_or_mismatched_truths():
    rng = np.random.default_rng(1)
    assert probe_words(_contexts(rng, 6, True), _contexts(rng, 6, True), min_examples=4) == {}
    x, truths = _contexts(rng, 10, True)
    with pytest.raises(ValueError, match="10 contexts but 9 truths"):
        probe_words((x, truths[:9]), (x, truths))


def test_the_command_on_a_smoke_checkpoint_writes_its_table(l2m_run: Path, tmp_path: Path, capsys):
    assert main(["analyze", "context-probe", str(l2m_run), "--split", "val", "--min-examples", "1",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    saved = json.loads((tmp_path / "context_probe.json").read_text())
    assert saved["task"] == "l2m" and saved["held_out"] == "val" and isinstance(saved["probes"], dict)
    assert "| kind | words |" in capsys.readouterr().out
