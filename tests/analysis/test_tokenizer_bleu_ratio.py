"""The tokenizer evaluation's BLEU ratio of reconstructed to recorded motions, with its paired
bootstrap interval, and how the report writes it."""

import pytest
from omegaconf import OmegaConf

from m2l_l2m.evaluation.reports import tokenizer_markdown
from m2l_l2m.evaluation.tokenizer import _ratio_interval

BOOTSTRAP = OmegaConf.create({"resamples": 200, "level": 0.9, "seed": 0})
REFERENCES = [["a person walks forward", "someone walks forward"], ["a person waves", "someone waves hello"],
              ["a person kicks a ball", "someone kicks"], ["a person jumps", "someone jumps up"]]  # fmt: skip


def test_the_same_descriptions_give_a_ratio_of_one_without_spread():
    recorded = ["a person walks forward", "a person waves", "someone kicks a ball", "a person jumps up"]
    ratio = _ratio_interval({"recorded": recorded, "rebuilt": list(recorded)}, REFERENCES, BOOTSTRAP)
    assert ratio == {"value": pytest.approx(1.0), "low": pytest.approx(1.0), "high": pytest.approx(1.0), "level": 0.9}


def test_worse_reconstructions_give_a_ratio_below_one_inside_its_interval():
    recorded = ["a person walks forward", "a person waves", "someone kicks a ball", "a person jumps up"]
    rebuilt = ["a person walks forward", "a person jumps up", "someone kicks a ball", "a person waves"]
    ratio = _ratio_interval({"recorded": recorded, "rebuilt": rebuilt}, REFERENCES, BOOTSTRAP)
    assert ratio["value"] < 1.0 and ratio["low"] <= ratio["value"] <= ratio["high"]


def test_no_ratio_where_the_recordings_score_zero():
    nothing = ["x y z w"] * 4
    assert _ratio_interval({"recorded": nothing, "rebuilt": nothing}, REFERENCES, BOOTSTRAP) is None


def _results(ratio):
    errors = {"rmse_z": 0.2, "rmse_degrees": {"left arm": 2.0}, "position_error_mm": 24.0,
              "root_path_error_mm": None, "root_end_error_mm": None}  # fmt: skip
    bleu = {"recorded": [0.25] * 5, "rebuilt": [0.2] * 5}
    if ratio is not ...:
        bleu["ratio"] = ratio
    return {"reconstruction": {"test": errors}, "codebook": {"size": 8, "test": {"used": 8, "perplexity": 7.0,
            "tokens": 80}}, "describer_bleu": {"test": bleu}, "describer": "m2l_root"}  # fmt: skip


def test_the_report_writes_the_interval_and_its_level():
    text = tokenizer_markdown(_results({"value": 0.8, "low": 0.71, "high": 0.93, "level": 0.95}))
    assert "| Test | 0.2500 | 0.2000 | 0.800 | 0.710 to 0.930 |" in text
    assert "Interval: 95 % paired bootstrap" in text


def test_the_report_reads_results_without_an_interval():
    for ratio in (None, ...):  # the recordings scored 0; results written before the interval
        text = tokenizer_markdown(_results(ratio))
        assert "| Test | 0.2500 | 0.2000 | 0.800 | - |" in text and "Interval:" not in text
