"""Two run folders compared to the last digit, paths and timings left out."""

import json

from m2l_l2m.research.compare_runs import compare_runs, differences, main, without_run_paths


def _run(root, value, spread, path="outputs/make_train/2026-12-24_01-45-28/m2l"):
    (root / "l2m" / "eval").mkdir(parents=True)
    results = {"checkpoint": path, "seconds": value, "rank_spread": {"test": {"ratio": spread}}}
    (root / "l2m" / "eval" / "results.json").write_text(json.dumps(results))
    (root / "comparison.md").write_text(f"| spread | {spread:.2f} |\n")
    (root / "logs").mkdir()
    (root / "logs" / "x.md").write_text(str(value))
    return root


def test_the_same_figures_in_other_folders_at_other_times_are_the_same(tmp_path):
    before = _run(tmp_path / "a", 1.0, 0.29275024897449436)
    after = _run(tmp_path / "b", 7.0, 0.29275024897449436, "outputs/make_train/2026-12-25_00-00-00/m2l")
    assert compare_runs(before, after) == {}
    assert main([str(before), str(after)]) == 0


def test_a_figure_that_moves_in_its_last_digit_is_found(tmp_path, capsys):
    before = _run(tmp_path / "a", 1.0, 0.2927502489744944)
    after = _run(tmp_path / "b", 1.0, 0.29275024897449436)
    found = compare_runs(before, after)
    assert found == {"l2m/eval/results.json": [".rank_spread.test.ratio: 0.2927502489744944 vs 0.29275024897449436"]}
    assert main([str(before), str(after)]) == 1
    assert "1 files differ" in capsys.readouterr().out


def test_differences_name_missing_keys_and_lengths():
    assert differences({"a": [1, 2]}, {"a": [1]}) == [".a: 2 items vs 1"]
    assert differences({"a": 1}, {"b": 1}) == [".a: only in before", ".b: only in after"]
    assert without_run_paths({"time": 3, "p": "x/make_train/2026-12-24_01-45-28/l2m"}) == {"p": "RUN/l2m"}
