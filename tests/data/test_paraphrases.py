"""The paraphrase set (tests/fixtures/language/paraphrases.json, written for the project: see
PROVENANCE.md) stays a test of language no model trains on: its verbs never occur in what the
synthetic grammar writes, and it covers every kind."""

import json
from collections import Counter

from helpers import FIXTURES

from m2l_l2m.data.synthetic.spec import KINDS
from m2l_l2m.data.synthetic.wording import grammar_words
from m2l_l2m.data.text import tokenize

PARAPHRASES = json.loads((FIXTURES / "language" / "paraphrases.json").read_text())


def test_the_paraphrases_cover_every_kind_with_at_least_four_sentences():
    counts = Counter(p["kind"] for p in PARAPHRASES)
    assert set(counts) == set(KINDS) and min(counts.values()) >= 4 and len(PARAPHRASES) >= 60
    assert all(p["verb"] in tokenize(p["text"]) for p in PARAPHRASES)


def test_the_grammar_never_writes_a_paraphrase_verb():
    written = grammar_words()
    leaked = sorted({p["verb"] for p in PARAPHRASES} & written)
    assert leaked == [], f"the grammar writes the paraphrases' verbs {leaked}: they would stop testing"


DEV = json.loads((FIXTURES / "language" / "paraphrases_dev.json").read_text())


def test_the_development_set_covers_every_kind_in_verbs_neither_the_grammar_nor_the_test_set_writes():
    counts = Counter(p["kind"] for p in DEV)
    assert set(counts) == set(KINDS) and min(counts.values()) >= 3
    assert all(p["verb"] in tokenize(p["text"]) for p in DEV)
    test_words = {t for p in PARAPHRASES for t in tokenize(p["text"])}
    written = grammar_words() | grammar_words(wording="annotators")
    assert sorted({p["verb"] for p in DEV} & (test_words | written)) == []
    assert sorted({p["verb"] for p in PARAPHRASES} & {t for p in DEV for t in tokenize(p["text"])}) == []
