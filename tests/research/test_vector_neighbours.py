"""The ceiling of frozen word vectors: a new word replaced by its nearest training word, the
sentence so rewritten read by the grammar's reader."""

import numpy as np

from m2l_l2m.data.lexicon import LexiconVocabulary
from m2l_l2m.data.word_vectors import WordVectors
from m2l_l2m.research.vector_neighbours import (
    lexicon_training_words,
    nearest_training_words,
    rewritten_kinds,
    sentence_set,
)

VECTORS = WordVectors("toy", ("walks", "waves", "strolls", "greets", "a", "person"),
                      np.array([[1, 0, 0], [0, 1, 0], [0.9, 0.2, 0], [0.1, 0.9, 0.1], [0, 0, 1], [0, 0.1, 1]],
                               dtype=np.float32))  # fmt: skip
TRAINING = ["PAD", "SOS", "EOS", "UNK", "a", "person", "walks", "waves"]


def test_each_new_word_goes_to_the_training_word_of_the_closest_vector():
    assert nearest_training_words(TRAINING, ["strolls", "greets", "zorblat"], VECTORS) == {
        "strolls": "walks", "greets": "waves"}  # fmt: skip


def test_the_rewritten_sentences_are_read_for_their_kind():
    entries = [{"text": "a person strolls", "kind": "walk"}, {"text": "a person greets", "kind": "walk"}]
    result = rewritten_kinds(entries, TRAINING, VECTORS)
    assert [r["rewritten"] for r in result["rows"]] == ["a person walks", "a person waves"]
    assert [r["read"] for r in result["rows"]] == ["walk", "wave"]
    assert result["read"] == 0.5 and result["per_kind"] == {"walk": 0.5}


class ToyLexicon:
    """Reads "strolls" as "walks" and "twice" (a count word, which keeps its reading) as "waves"."""

    def nearest(self, word):
        return {"strolls": "walks", "twice": "waves"}.get(word)


def test_the_lexicon_rewrites_new_words_and_leaves_count_words_alone():
    vocab = LexiconVocabulary([*TRAINING, "strolls"], len(TRAINING), ToyLexicon())
    found = lexicon_training_words(TRAINING, ["strolls", "twice", "zorblat"], vocab)
    assert found == {"strolls": "walks"}
    entries = [{"text": "a person strolls twice", "kind": "walk"}]
    result = rewritten_kinds(entries, TRAINING, vocab, lexicon_training_words)
    assert result["rows"][0]["rewritten"] == "a person walks twice" and result["read"] == 1.0


def test_the_sets_are_named_or_read_from_a_file(tmp_path):
    assert len(sentence_set("paraphrases")) >= 60 and len(sentence_set("dev")) >= 45
    assert all("kind" in e for e in sentence_set("kitml"))
    (tmp_path / "mine.json").write_text('[{"text": "a person walks", "kind": "walk"}]')
    assert sentence_set(str(tmp_path / "mine.json")) == [{"text": "a person walks", "kind": "walk"}]
