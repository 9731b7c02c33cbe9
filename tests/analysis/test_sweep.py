import csv
import json
from pathlib import Path

import pytest
import yaml

from m2l_l2m.analysis.sweep import read_sweep, summarize, swept_parameters


def _job(sweep: Path, name: str, overrides: list[str], metrics: dict | None, status: str = "finished", **extra):
    folder = sweep / name
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    if metrics is not None:
        payload = {"status": status, "metrics": metrics, "epochs": 4, "optimized_metric": "val/bleu_rank1", **extra}
        (folder / "metrics.json").write_text(json.dumps(payload))


@pytest.fixture
def sweep(tmp_path: Path) -> Path:
    root = tmp_path / "multirun"
    fixed = ["experiment=synthetic_m2l", "trainer.max_epochs=4"]
    low, high = ["model.net.dropout=0.2", "model.optim.lr=0.001"], ["model.net.dropout=0.4", "model.optim.lr=0.001"]
    _job(root, "0", [*low, *fixed], {"val/bleu_rank1": 0.21, "val/loss": 1.5})
    _job(root, "1", [*high, *fixed], {"val/bleu_rank1": 0.25, "val/loss": 1.4})
    failed = ["model.net.dropout=0.2", "model.optim.lr=0.003"]
    _job(root, "2", [*failed, *fixed], {}, status="failed", error="ValueError: x")
    _job(root, "10", ["model.net.dropout=0.4", "model.optim.lr=0.003", *fixed], None)  # killed before the end
    (root / "multirun.yaml").write_text("{}")
    return root


def test_jobs_are_read_in_numeric_order_with_their_status(sweep: Path):
    jobs = read_sweep(sweep)
    assert [(j.name, j.status) for j in jobs] == [("0", "finished"), ("1", "finished"), ("2", "failed"),
                                                   ("10", "unfinished")]  # fmt: skip
    assert jobs[0].overrides["model.optim.lr"] == 0.001 and jobs[0].overrides["trainer.max_epochs"] == 4
    assert swept_parameters(jobs) == ["model.net.dropout", "model.optim.lr"]


def test_summary_table_sorts_by_the_optimised_metric(sweep: Path):
    result = summarize(sweep)
    assert result["metric"] == "val/bleu_rank1"
    lines = result["markdown"].strip().splitlines()
    assert lines[0] == "# Sweep multirun: 4 jobs (2 finished, 1 failed, 1 unfinished), by val/bleu_rank1"
    assert lines[2] == "| job | status | model.net.dropout | model.optim.lr | val/bleu_rank1 | val/loss | epochs |"
    assert lines[4:] == [
        "| 1 | finished | 0.4 | 0.001 | 0.25 | 1.4 | 4 |",
        "| 0 | finished | 0.2 | 0.001 | 0.21 | 1.5 | 4 |",
        "| 2 | failed: ValueError: x | 0.2 | 0.003 | - | - | 4 |",
        "| 10 | unfinished | 0.4 | 0.003 | - | - | - |",
    ]
    with (sweep / "summary.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[1] == ["1", "finished", "0.4", "0.001", "0.25", "1.4", "4"]
    for param in ("model.net.dropout", "model.optim.lr"):
        assert (sweep / f"summary_{param}.png").stat().st_size > 1000


def test_a_loss_sorts_ascending_and_output_can_go_elsewhere(sweep: Path, tmp_path: Path):
    result = summarize(sweep, metric="val/loss", out_dir=tmp_path / "elsewhere")
    assert [r.split(" | ")[0] for r in result["markdown"].strip().splitlines()[4:6]] == ["| 1", "| 0"]
    assert (tmp_path / "elsewhere" / "summary.md").is_file() and not (sweep / "summary.md").exists()


def test_a_folder_without_jobs_is_a_clear_error(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="holds no job folders"):
        summarize(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such sweep folder"):
        summarize(tmp_path / "nope")
