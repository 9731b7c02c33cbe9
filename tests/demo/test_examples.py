"""The demo page's example sentences: one tells two steps, and each is in the words the synthetic
grammar writes (an example that the default models read as unknown words would mislead)."""

from m2l_l2m.data.synthetic.language import read_steps
from m2l_l2m.data.synthetic.wording import grammar_words
from m2l_l2m.data.text import tokenize
from m2l_l2m.demo.app import EXAMPLE_SENTENCES


def test_an_example_tells_two_steps_in_order_and_every_word_is_the_grammars():
    steps = [[s["kind"] for s in read_steps(sentence)] for sentence in EXAMPLE_SENTENCES]
    assert ["walk", "wave"] in steps
    assert sum(len(s) == 1 for s in steps) == len(EXAMPLE_SENTENCES) - 1
    written = grammar_words()
    unknown = {w for sentence in EXAMPLE_SENTENCES for w in tokenize(sentence)} - written
    assert unknown == set()
