"""Both directions trained and evaluated on a corpus of motions of several steps (``tiny_steps``):
the describer's validation logs the steps named in order, ``m2l-eval`` of each direction writes its
table of the motions (sentences) of several steps, for seen and held-out orders."""

import json
from pathlib import Path

import pytest
from helpers import run_tool

pytestmark = pytest.mark.slow  # two trainings and two evaluations: about a minute


def test_both_directions_report_the_steps_on_a_corpus_of_steps(tmp_path: Path):
    m2l, l2m = tmp_path / "m2l", tmp_path / "l2m"
    common = ["experiment=smoke", "data.preset=tiny_steps", "logger=none", f"paths.output_root={tmp_path}"]
    describer = ["model.net.attention=true", "model.net.input_feeding=true", "model.net.coverage=true"]
    run_tool("m2l-train", *common, *describer, f"hydra.run.dir={m2l}")
    metrics = json.loads((m2l / "metrics.json").read_text())["metrics"]
    assert 0.0 <= metrics["val/steps_in_order"] <= 1.0
    run_tool("m2l-train", *common, "task=l2m", f"roundtrip.m2l_ckpt={m2l}", f"hydra.run.dir={l2m}")
    run_tool("m2l-eval", f"ckpt_path={m2l}", "splits=[test]", f"hydra.run.dir={m2l}/eval")
    described = json.loads((m2l / "eval" / "results.json").read_text())["step_accuracy"]["test"]
    assert described["held_out"]["n"] > 0 and set(described["seen"]) == {"n", "in_order", "both_kinds"}
    from m2l_l2m.research.second_step import own_descriptions
    from m2l_l2m.research.step_attention import step_attention

    looked = step_attention(str(m2l), "test")
    assert looked["references"] > 0 and 0.0 <= looked["own_step"] <= 1.0 and 0.0 <= looked["later_at_end"] <= 1.0
    own = own_descriptions(str(m2l), str(m2l / "eval" / "hypotheses.jsonl"), "test")
    assert set(own) == {"in_order", "stopped"} and sum(v["n"] for v in own.values()) > 0
    from m2l_l2m.research.segment_describe import segment_describe

    cut = segment_describe(str(m2l), "test")  # the describer a step at a time, at the true steps
    assert cut["by_steps"]["held_out"]["n"] == described["held_out"]["n"] and "learnt" not in cut
    # a clause per step, joined by "and then" (a smoke model's clauses may be empty words)
    assert all(e["by_steps"].count("and then") >= e["steps"].count(">") for e in cut["examples"])
    run_tool("m2l-eval", f"ckpt_path={l2m}", f"roundtrip.m2l_ckpt={m2l}", "splits=[test]", f"hydra.run.dir={l2m}/eval")
    generated = json.loads((l2m / "eval" / "results.json").read_text())["step_generation"]["test"]
    assert generated["held_out"]["n"] > 0 and 0.0 <= generated["held_out"]["generated"] <= 1.0
    assert generated["transitions"]["recorded"]["peak"] > 0
    assert "## Sentences of several steps" in (l2m / "eval" / "results.md").read_text()
    # the judge's and the round trip's figures count the sentences of motions of one action only
    results = json.loads((l2m / "eval" / "results.json").read_text())
    sentences = len((l2m / "eval" / "roundtrip.jsonl").read_text().splitlines())
    steps = generated["seen"]["n"] + generated["held_out"]["n"]
    assert 0 < results["semantic_accuracy"]["test"]["n"] <= sentences - steps
