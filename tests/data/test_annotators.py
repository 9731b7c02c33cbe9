"""The annotators' wording (data/synthetic/annotators.py, presets ``*_annotators``): what it writes,
that the reader reads it, and that the motions and the grammar's own corpora stay as they were."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import FIXTURES

from m2l_l2m.data.synthetic.annotators import as_gerund, reword, walks_back
from m2l_l2m.data.synthetic.language import attributes, describe, read_steps
from m2l_l2m.data.synthetic.release import PRESETS, default_release_dir, generate_record, motion_ids
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.synthetic.wording import grammar_words


class Draws:
    """An rng whose ``random()`` gives the listed values in turn and whose ``integers(n)`` gives 0."""

    def __init__(self, *values: float) -> None:
        self.values = list(values)

    def random(self) -> float:
        return self.values.pop(0)

    def integers(self, n: int) -> int:
        return 0


def test_a_verb_becomes_its_noun_and_a_gait_starts():
    assert reword("kick", "kicks", ["a ball"], ["with the left foot"], None, Draws(0.0, 0.9)) == [
        "gives a kick", "with the left foot"]  # fmt: skip
    assert reword("walk", "walks", [], ["forward"], "forward", Draws(0.0)) == ["starts to walk", "forward"]
    turn = reword("turn", "turns", [], ["around to the left"], "left", Draws(0.0, 0.9))
    assert turn == ["makes a turn", "to the left"]
    assert reword("wipe", "wipes", ["a table"], [], None, Draws(0.9)) == ["wipes", "a table"]  # the draw keeps it


def test_a_turn_s_sense_a_push_s_origin_and_the_adverb_before_the_verb():
    assert reword("turn", "turns", [], ["to the right", "slowly"], "right", Draws(0.0, 0.1)) == [
        "turns", "clockwise", "slowly"]  # fmt: skip
    assert reword("pushed", "is pushed", [], ["backwards"], "backward", Draws(0.0)) == ["is pushed", "from the front"]
    assert reword("wipe", "wipes", ["a table"], ["slowly"], None, Draws(0.0, 0.1)) == ["slowly", "wipes", "a table"]


def test_the_reader_reads_the_annotators_forms():
    assert attributes("a person turns counterclockwise")["direction"] == "left"
    assert attributes("someone turns clockwise slowly")["direction"] == "right"
    assert attributes("a man is pushed from the front")["direction"] == "backward"
    assert attributes("a person gives a kick with the left foot")["kind"] == "kick"
    assert attributes("a human makes a throwing gesture with the right hand")["kind"] == "throw"
    steps = read_steps("a person walks forward, makes a half turn and walks back")
    assert [s["kind"] for s in steps] == ["walk", "turn", "walk"]


def test_gerunds_of_the_annotators_forms_and_the_walk_back():
    gerunds = {"walks": "walking"}
    assert as_gerund("makes a quarter turn to the left", gerunds) == "making a quarter turn to the left"
    assert as_gerund("slowly walks forward", gerunds) == "slowly walking forward"
    assert as_gerund("walks forward", gerunds) is None  # the grammar's own form: its own gerund
    kinds, directions = ["walk", "turn", "walk"], ["forward", "left", "forward"]
    clauses = ["walks forward", "turns around", "walks forward slowly"]
    assert walks_back(clauses, kinds, directions, [None, np.pi, None], Draws(0.0)) == [
        "walks forward", "turns around", "walks back"]  # fmt: skip
    assert walks_back(clauses, kinds, directions, [None, np.pi / 2, None], Draws(0.0)) == clauses  # a quarter turn


def test_the_annotators_corpus_has_the_grammar_s_motions_and_other_words():
    preset, grammar = PRESETS["tiny_annotators"], PRESETS["tiny"]
    ids = motion_ids(preset, 0)
    changed = 0
    for index in range(12):
        ours = {f.name: f.data for f in generate_record(preset, 0, index, ids[index])}
        theirs = {f.name: f.data for f in generate_record(grammar, 0, index, ids[index])}
        motion = next(name for name in ours if name.endswith(".xml"))
        assert ours[motion] == theirs[motion]
        annotations = next(name for name in ours if name.endswith("_annotations.json"))
        changed += ours[annotations] != theirs[annotations]
    assert changed >= 2
    # the grammar's corpora keep their folders (and so their caches)
    assert default_release_dir("small", 0).name == "synthetic-small-seed0-2b96085b"
    assert default_release_dir("small_annotators", 0) != default_release_dir("small", 0)


def test_the_annotators_wording_writes_the_new_words_and_no_paraphrase_verb():
    written, plain = grammar_words(wording="annotators"), grammar_words()
    assert {"makes", "gives", "starts", "clockwise", "counterclockwise", "quarter", "half", "back"} <= written - plain
    paraphrases = json.loads((FIXTURES / "language" / "paraphrases.json").read_text())
    assert sorted({p["verb"] for p in paraphrases} & written) == []
    assert "behind" not in written


def test_an_unknown_wording_is_refused():
    with pytest.raises(ValueError, match="wording"):
        describe(MotionSpec.sample(np.random.default_rng(0)), np.random.default_rng(0), "poetry")
