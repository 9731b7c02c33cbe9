"""The count figure's own reader of sentences: the forms annotators write, the grammar's sentences
read as the model's count input reads them (so the figures do not move), and no shared code."""

import ast
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.synthetic.language import describe
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.text import named_count, tokenize
from m2l_l2m.evaluation.count_reading import read_count

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "m2l_l2m"


@pytest.mark.parametrize("sentence, count", [
    ("a person waves 3 times with the left hand", 3), ("someone jumps thrice", 3),
    ("a man stomps a couple of times", 2), ("a person squats four times in a row", 4),
    ("someone does two successive squats", 2), ("a woman performs three consecutive jumps", 3),
    ("the person takes four steps forward", 4), ("a person bows once, then waves twice", 1),
    ("someone kicks 5 repetitions", 5), ("a person waves one time", 1), ("a person waves", None),
    ("a person walks forward two metres", None),
])  # fmt: skip
def test_the_forms_annotators_write(sentence, count):
    assert read_count(sentence) == count


def test_the_grammars_sentences_read_as_the_models_count_input_reads_them():
    rng = np.random.default_rng(0)
    for _ in range(5000):
        text = describe(MotionSpec.sample(rng), rng)
        tokens = tokenize(text)
        assert read_count(" ".join(tokens)) == named_count(tokens), text


def test_the_count_reader_shares_no_code_with_the_models_count_input():
    tree = ast.parse((PACKAGE / "evaluation" / "count_reading.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}  # fmt: skip
    assert not {m for m in imported if m and m.startswith("m2l_l2m")}, imported
