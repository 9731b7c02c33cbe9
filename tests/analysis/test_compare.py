"""m2l compare: language-to-motion evaluations side by side."""

import json
from pathlib import Path

import pytest

from m2l_l2m.analysis.compare import comparison_markdown, load_results, summary_row


def _results(bleu: float, judge: float) -> dict:
    return {
        "task": "l2m",
        "roundtrip_bleu": {"test": [bleu, 0.1, 0.1, 0.1, 0.1]},
        "relative": {"test": [0.9, 0.5, 0.5, 0.5, 0.5]},
        "semantic_accuracy": {
            "test": {
                "kind": 0.5,
                "side": 0.25,
                "side_named": 4,
                "direction": None,
                "direction_named": 0,
                "sentence_direction": 0.75,
                "sentence_direction_named": 8,
                "kind_all_ranks": 0.625,
            }  # fmt: skip
        },
        "kind_fidelity": {"test": {"rank1": judge, "all": 0.1}},
        "generated_vs_recorded": {
            "test": {
                "walk": {"ratio": {"mean_abs_velocity": 1.2, "duration": 0.5}},
                "run": {"ratio": {"mean_abs_velocity": 3.0, "duration": 1.0}},
                "all": {},
            }
        },  # fmt: skip
        "count_fidelity": {"test": {"generated": 0.5, "n": 8}},
        "rank_spread": {"test": {"ratio": 0.456}},
    }


def test_a_column_per_model_and_a_row_per_measure():
    row = summary_row(_results(0.25, 0.3), "test")
    assert row["bleu"] == "0.2500" and row["relative"] == "90.0 %" and row["side"] == "25.0 % (4)"
    assert row["direction"] == "-" and row["judge_joints"] == "30.0 %"  # no joints-only judge: the judge's
    assert row["sentence_direction"] == "75.0 % (8)"
    older = _results(0.25, 0.3)
    del older["semantic_accuracy"]["test"]["sentence_direction"]  # an evaluation from before the row
    assert summary_row(older, "test")["sentence_direction"] == "-"
    assert row["kind_all_ranks"] == "62.5 %" and summary_row(older, "test")["kind_all_ranks"] == "62.5 %"
    del older["semantic_accuracy"]["test"]["kind_all_ranks"]
    assert summary_row(older, "test")["kind_all_ranks"] == "-"
    assert row["velocity"] == "1 of 2" and row["duration"] == "1 of 2"
    assert row["count"] == "50.0 % of 8" and row["spread"] == "0.46"
    table = comparison_markdown([("a", _results(0.25, 0.3)), ("b", _results(0.5, 0.7))])
    lines = table.splitlines()
    assert lines[0] == "| test | a | b |" and lines[2] == "| round trip BLEU-4, rank 1 | 0.2500 | 0.5000 |"
    assert "| independent judge, rank 1 | 30.0 % | 70.0 % |" in lines


def test_only_language_to_motion_evaluations_are_compared(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="no results.json"):
        load_results(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps({"task": "m2l"}))
    with pytest.raises(ValueError, match="'m2l'"):
        load_results(tmp_path)


def test_the_protocol_rows_come_from_an_evaluation_with_an_evaluator():
    results = _results(0.25, 0.3)
    assert summary_row(results, "test")["r_precision"] == "-"  # evaluated without protocol.evaluator
    est = lambda m: {"mean": m, "interval": 0.01}  # noqa: E731
    results["protocol"] = {"split": "test", "real": {"top1": est(0.5), "top3": est(0.9), "fid": est(0.02)},
                           "models": {"l2m": {"top1": est(0.25), "top3": est(0.6), "fid": est(1.5),
                                              "multimodality": est(0.3)}}}  # fmt: skip
    row = summary_row(results, "test")
    assert row["r_precision"] == "0.250 / 0.600 (0.500 / 0.900)"
    assert row["fid"] == "1.500 (0.020)" and row["multimodality"] == "0.300"
    results["protocol"]["split"] = "train"
    assert summary_row(results, "test")["fid"] == "-"


def test_ranks_kinds_counts_each_rank_and_the_sentences_whose_ranks_all_keep_the_kind():
    from m2l_l2m.evaluation.l2m import ranks_kinds

    ranked = [["a person walks", "a person walks slowly", "a person runs"],
              ["someone waves", "someone waves twice", "a person waves"]]  # fmt: skip
    result = ranks_kinds(ranked, ["walk", "wave"])
    assert result["kind_by_rank"] == [1.0, 1.0, 0.5] and result["kind_all_ranks"] == 0.5
    assert ranks_kinds([], []) == {"kind_by_rank": [], "kind_all_ranks": None}
