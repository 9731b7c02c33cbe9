"""The input's clause splitter (data/clauses.py): one clause per step, apart from the scorer's reader."""

import ast
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.clauses import learn_openers, split_clauses, subject_length
from m2l_l2m.data.synthetic.language import describe, describe_steps
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.text import tokenize

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "m2l_l2m"
OPENERS = frozenset({"walks", "turns", "kicks", "is", "throws", "squats", "gets", "bows", "stirs"})


def split(sentence: str, openers=OPENERS) -> list[str]:
    return [" ".join(c) for c in split_clauses(tokenize(sentence), openers)]


@pytest.mark.parametrize(
    ("sentence", "clauses"),
    [
        ("A man walks forward and then turns around.", ["a man walks forward", "a man turns around"]),
        (
            "The subject first jumps forward, then stomps four times",
            ["the subject jumps forward", "the subject stomps four times"],
        ),
        (
            "After turning right, a woman is pushed very slowly",
            ["a woman is turning right", "a woman is pushed very slowly"],
        ),
        ("a man kicks a ball. afterwards the person stomps.", ["a man kicks a ball", "the person stomps"]),
        # the comma is gone from the tokens: the second verb opens the second clause
        (
            "the subject bows once, throws a ball and finally squats down",
            ["the subject bows once", "the subject throws a ball", "the subject squats down"],
        ),
        (
            "walks forward, turns around and walks back",
            ["a person walks forward", "a person turns around", "a person walks back"],
        ),
    ],
)
def test_split_clauses_gives_one_sentence_per_step(sentence, clauses):
    assert split(sentence) == clauses


@pytest.mark.parametrize(
    "sentence",
    [
        "A woman is walking fast and stops.",
        "A person jogs forwards and then stands still",
        "someone waves with both hands",
        "a person waves 3 times with the left hand",
    ],
)
def test_a_sentence_of_one_action_stays_whole(sentence):
    assert split(sentence) == [" ".join(tokenize(sentence))]


def test_without_openers_a_comma_list_is_not_cut():
    assert split("the subject bows once, throws a ball", openers=frozenset()) == ["the subject bows once throws a ball"]


def test_subject_length():
    assert subject_length(["a", "person", "walks"]) == 2
    assert subject_length(["someone", "walks"]) == 1
    assert subject_length(["walks", "to", "the", "left"]) == 0
    assert subject_length(["to", "the", "left"], at=1) == 0


def test_learn_openers_keeps_the_words_after_the_subject_only():
    sentences = [
        tokenize(s)
        for s in [
            "a man walks forward",
            "someone walks in a circle",
            "the person walks",
            "a woman walks slowly",
            "he walks",
            "a man waves",
            "a man turns the wheel",
        ]
    ]
    sentences += [tokenize("a man kicks the ball") for _ in range(5)] + [tokenize("the ball rolls") for _ in range(5)]
    assert learn_openers(sentences) == frozenset({"walks", "kicks"})  # waves: once; ball: not after a subject


def test_generated_captions_split_into_their_steps():
    rng = np.random.default_rng(0)
    specs = [MotionSpec.sample(rng) for _ in range(60)]
    singles = [tokenize(describe(s, rng)) for s in specs]
    openers = learn_openers(singles)
    for i in range(0, 58, 2):
        a, b = specs[i], specs[i + 1]
        if a.kind == b.kind:
            continue
        tokens = tokenize(describe_steps([a, b], rng))
        assert len(split_clauses(tokens, openers)) == 2, tokens
    for tokens in singles:
        assert len(split_clauses(tokens, openers)) == 1, tokens


def test_the_clause_splitter_shares_no_code_with_the_description_reader():
    tree = ast.parse((PACKAGE / "data" / "clauses.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}  # fmt: skip
    assert not {m for m in imported if m and m.startswith("m2l_l2m")}, imported
