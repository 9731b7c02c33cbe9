"""What the synthetic grammar writes against real captions (data/synthetic/wording.py) and the
fixture of real KIT-ML train captions (tests/fixtures/language/kitml_train_captions.json)."""

import json
from collections import Counter

import pytest
from helpers import FIXTURES

from m2l_l2m.data.synthetic.spec import KINDS
from m2l_l2m.data.synthetic.wording import grammar_words, wording_share, writes_verb

CAPTIONS = json.loads((FIXTURES / "language" / "kitml_train_captions.json").read_text())


def test_a_verb_counts_in_any_form_the_grammar_writes():
    words = {"walks", "squatting", "waving", "stops", "bowed"}
    assert [writes_verb(v, words) for v in ("walk", "squat", "wave", "stop", "bow", "run")] == [True] * 5 + [False]
    share = wording_share(["A person walks, fast!", "someone runs"], [["walk"], ["run"]], {"a", "person", "walks"})
    assert share == {"tokens": 6, "token_share": pytest.approx(3 / 6), "verbs": 2, "verb_share": 0.5}


def test_the_grammar_writes_its_kinds_and_its_step_words():
    words = grammar_words(samples=500)
    assert {"walks", "turns", "around", "then", "afterwards", "finally", "left", "right"} <= words
    assert grammar_words.__wrapped__(samples=500) == words  # seeded: drawn again, the same words


def test_the_caption_fixture_is_labelled_once_per_caption_with_the_corpus_kinds():
    rows = CAPTIONS["captions"]
    assert len(rows) == 246 and len({r["id"] for r in rows}) == 107 and len(CAPTIONS["missing"]) == 53
    assert not {r["id"] for r in rows} & set(CAPTIONS["missing"])
    for r in rows:
        assert sum(key in r for key in ("kind", "steps", "outside")) == 1, r
        assert r.get("kind", "walk") in KINDS and all(k in KINDS for k in r.get("steps", []))
        assert len(r.get("steps", [0, 0])) >= 2
    kinds = Counter(r["kind"] for r in rows if "kind" in r)
    assert sum(kinds.values()) == 148 and kinds.most_common(1) == [("walk", 85)]
