"""`m2l seeds`: several make-train folders' figures in one table, mean, range and each seed."""

import json
from pathlib import Path

import pytest

from m2l_l2m.analysis.seeds import load_run, seeds_markdown
from m2l_l2m.cli.main import main


def _run(root: Path, name: str, in_order: float | None, kind: float, judge: float | None) -> Path:
    folder = root / name
    m2l = {"bleu": {"test": [0.3]}, "baselines": {"test": {"nearest_neighbour": 0.2}},
           "semantic_accuracy": {"test": {"kind": kind}},
           "step_accuracy": {"test": {"seen": {"in_order": in_order}, "held_out": {"in_order": None}}}}  # fmt: skip
    for stage, results in (("m2l_root", m2l), ("l2m_tokens", {"kind_fidelity": {"test": {"rank1": judge}}})):
        (folder / stage / "eval").mkdir(parents=True)
        (folder / stage / "eval" / "results.json").write_text(json.dumps(results))
    return folder


def test_mean_range_and_each_seed_and_rows_measured_nowhere_left_out(tmp_path: Path, capsys):
    runs = [_run(tmp_path, f"seed{s}", v, k, j) for s, v, k, j in ((0, 0.5, 0.9, 0.8), (1, 0.25, 1.0, None),
                                                                   (2, 0.75, 0.95, 0.9))]  # fmt: skip
    table = seeds_markdown([(r.name, load_run(r)) for r in runs])
    assert "| describer: steps in order, seen orders | 50.0 % | 25.0 % - 75.0 % | 50.0 % | 25.0 % | 75.0 % |" in table
    assert "| describer: kind (one action) | 95.0 % | 90.0 % - 100.0 % |" in table
    assert "| describer: BLEU-4 / nearest neighbour | 1.50 | 1.50 - 1.50 |" in table
    assert "| token model: judge, rank 1 | 85.0 % | 80.0 % - 90.0 % | 80.0 % | - | 90.0 % |" in table
    assert "held-out" not in table and "mixture" not in table  # measured in no run
    out = tmp_path / "seeds.md"
    assert main(["seeds", *map(str, runs), "--out", str(out)]) == 0
    assert out.read_text() == table == capsys.readouterr().out


def test_a_folder_without_evaluations_and_a_wrong_count_of_names_are_refused(tmp_path: Path):
    with pytest.raises(ValueError, match="holds no <stage>/eval/results.json"):
        load_run(tmp_path)
    run = _run(tmp_path, "seed0", 0.5, 0.9, 0.8)
    assert main(["seeds", str(run), "--names", "a", "b"]) == 2
