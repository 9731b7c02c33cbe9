"""`make train`'s schedule and resumption, with stand-ins for m2l-train, m2l-eval and m2l that only sleep.

The order-only prerequisites of the Makefile (two lanes when JOBS=2) must hold whatever each stage
takes: a stage starts only after the stages it is ordered behind have finished.
"""

import re
import shutil
import stat
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LINE = re.compile(r"^\d\d:\d\d:\d\d  (\S+): (started|done)")

# a stage's stand-in duration in seconds: the lanes' order matters, not the lengths
FAKE_TRAIN = """#!/bin/bash
case "$*" in
  *synthetic_root_m2l*) sleep 0.6;; *synthetic_l2m_tokens*) sleep 0.7;; *synthetic_tokenizer*) sleep 0.2;;
  *) sleep 0.3;;
esac
"""
FAKE_EVAL = "#!/bin/bash\nsleep 0.1\n"
FAKE_M2L = '#!/bin/bash\n# m2l compare ... --out FILE\necho "| the table |" > "${@: -1}"\n'


def _fake_bin(folder: Path) -> Path:
    folder.mkdir()
    for name, text in {"m2l-train": FAKE_TRAIN, "m2l-eval": FAKE_EVAL, "m2l": FAKE_M2L}.items():
        path = folder / name
        path.write_text(text)
        path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return folder


def _make_train(bin_dir: Path, run_dir: Path, jobs: int = 2) -> list[tuple[str, str]]:
    """Run `make train` with the stand-ins; the (stage, started|done) events in the order printed.

    The set-up stamp is a file of the test's own, newer than pyproject.toml: naming an existing file of
    the checkout (Makefile) made make run the set-up recipe wherever pyproject.toml was checked out
    after it (a fresh clone), with the stand-ins' BIN.
    """
    stamp = bin_dir.parent / "installed"
    stamp.touch()
    out = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "train",
            f"BIN={bin_dir}",
            f"TRAIN_STAMP={stamp}",
            f"RUN_DIR={run_dir}",
            f"JOBS={jobs}",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, f"make train exited {out.returncode}:\n{out.stdout}\n{out.stderr}"
    return [m.groups() for m in map(LINE.match, out.stdout.splitlines()) if m]


pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


def test_two_lanes_keep_their_order(tmp_path):
    events = _make_train(_fake_bin(tmp_path / "bin"), tmp_path / "run")
    at = {event: i for i, event in enumerate(events)}
    stages = {"tokenizer", "m2l_root", "m2l", "l2m", "l2m_tokens", "evaluator"}
    evaluations = {f"{s}-eval" for s in stages}
    assert {s for s, what in events if what == "done"} == stages | evaluations
    assert set(events[:2]) == {("m2l_root", "started"), ("tokenizer", "started")}
    ordered_behind = {  # stage: the stages it starts after
        "m2l": ["tokenizer"],
        "l2m": ["m2l"],
        "l2m_tokens": ["m2l_root", "tokenizer"],
        "evaluator": ["l2m_tokens"],
        "m2l-eval": ["l2m", "l2m_tokens"],
        "m2l_root-eval": ["l2m", "l2m_tokens"],
        "tokenizer-eval": ["l2m", "l2m_tokens"],
        "l2m-eval": ["l2m", "evaluator"],
        "l2m_tokens-eval": ["l2m_tokens", "evaluator"],
    }
    for stage, before in ordered_behind.items():
        for other in before:
            assert at[(stage, "started")] > at[(other, "done")], f"{stage} started before {other} was done"
    assert (tmp_path / "run" / "comparison.md").read_text() == "| the table |\n"


def test_a_finished_run_starts_nothing_again(tmp_path):
    bin_dir = _fake_bin(tmp_path / "bin")
    _make_train(bin_dir, tmp_path / "run")
    (tmp_path / "run" / ".done" / "l2m-eval").unlink()  # as if killed during the last evaluation
    assert _make_train(bin_dir, tmp_path / "run") == [("l2m-eval", "started"), ("l2m-eval", "done")]


def test_other_job_counts_keep_only_the_dependencies(tmp_path):
    events = _make_train(_fake_bin(tmp_path / "bin"), tmp_path / "run", jobs=4)
    at = {event: i for i, event in enumerate(events)}
    # with four slots the evaluator need not wait for the token model
    assert at[("evaluator", "started")] < at[("l2m_tokens", "done")]
