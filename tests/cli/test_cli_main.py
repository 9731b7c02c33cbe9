import json
import sys
from pathlib import Path

import pytest
from helpers import zip_folder

from m2l_l2m.cli.main import main


def _stats(capsys, *args: str) -> dict:
    assert main(["data", "stats", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_stats_on_a_folder_and_a_zip_agree(real_release: Path, tmp_path: Path, capsys):
    folder = _stats(capsys, str(real_release))
    zipped = _stats(capsys, str(zip_folder(real_release, tmp_path / "r.zip")))
    assert folder == zipped
    assert folder["before"] == {"motions": 2, "annotations": 3, "hours": 0.002, "words": 12, "vocabulary": 10}
    assert folder["after"]["motions"] == 2
    assert folder["skipped"] == []


def test_stats_of_a_folder_with_no_release_says_what_was_expected(tmp_path: Path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["data", "stats", str(empty)]) == 2
    err = capsys.readouterr().err
    assert f"{empty}: no motion record; expected a KIT-ML release" in err
    humanml = tmp_path / "humanml3d"
    (humanml / "new_joint_vecs").mkdir(parents=True)
    (humanml / "texts").mkdir()
    assert main(["data", "stats", str(humanml), "--json"]) == 2
    assert "HumanML3D layout" in capsys.readouterr().err


def test_stats_table_is_printed(real_release: Path, capsys):
    assert main(["data", "stats", str(real_release)]) == 0
    out = capsys.readouterr().out
    assert "before" in out and "after" in out and "vocabulary" in out


def test_stats_with_skip_lists_bad_records(real_release: Path, capsys):
    (real_release / "00003_annotations.json").write_text("[1]")
    assert main(["data", "stats", str(real_release), "--json"]) == 2
    assert "00003_annotations.json: item 0: expected a string" in capsys.readouterr().err
    result = _stats(capsys, str(real_release), "--on-error", "skip")
    assert result["before"]["motions"] == 1
    assert [s["id"] for s in result["skipped"]] == ["00003"]


def test_stats_filter_counts_on_synthetic(tiny_release: Path, capsys):
    result = _stats(capsys, str(tiny_release))
    assert result["before"]["motions"] == 60
    assert result["after"]["motions"] < 60
    assert result["after"]["annotations"] <= result["before"]["annotations"]


@pytest.mark.slow
def test_synth_writes_refuses_and_plots(tmp_path: Path, capsys):
    out = tmp_path / "corpus"
    assert main(["data", "synth", "--preset", "tiny", "--seed", "2", "--out", str(out), "--plot",
                 "--plot-dir", str(tmp_path / "plots")]) == 0  # fmt: skip
    assert len(list(out.glob("*_mmm.xml"))) == 60
    pngs = sorted(p.stem for p in (tmp_path / "plots").glob("*.png"))
    assert len(pngs) >= 10 and "walk" in pngs
    assert main(["data", "synth", "--preset", "tiny", "--out", str(out)]) == 2
    assert "not empty; pass --force" in capsys.readouterr().err
    assert main(["data", "synth", "--preset", "nope", "--out", str(tmp_path / "x")]) == 2
    assert "unknown preset 'nope'" in capsys.readouterr().err
    assert main(["data", "synth", "--seed", "-3", "--out", str(tmp_path / "x")]) == 2
    assert "non-negative" in capsys.readouterr().err


def test_console_script_is_installed():
    bin_dir = Path(sys.executable).parent
    if not (bin_dir / "m2l").exists():
        pytest.skip("not running from the project's virtual environment")
    import subprocess

    result = subprocess.run([str(bin_dir / "m2l"), "data", "--help"], capture_output=True, text=True, check=True)
    assert "stats" in result.stdout and "synth" in result.stdout


def test_prepare_builds_the_cache_then_reuses_it(tiny_release: Path, tmp_path: Path, capsys):
    args = ["data", "prepare", str(tiny_release), "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "motions (train" in first and "vocabulary" in first
    assert len(list((tmp_path / "cache").glob("corpus-*.pt"))) == 1
    assert main(args) == 0
    assert capsys.readouterr().out.split(";")[0] == first.split(";")[0]
