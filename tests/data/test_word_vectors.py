"""Pretrained word vectors: the installed GloVe package read as it ships, the input vocabulary that
keeps the training words' ids, and each id's row of vectors."""

import numpy as np
import pytest

from m2l_l2m.data.text import Vocabulary
from m2l_l2m.data.word_vectors import WordVectors, input_vocabulary, load_word_vectors, vector_table
from m2l_l2m.errors import ConfigError

VECTORS = WordVectors("toy", ("the", "walks", "strolls"), np.array([[1, 0], [0, 1], [0, 2]], dtype=np.float32))


def test_the_installed_glove_package_reads_the_most_frequent_words_first():
    glove = load_word_vectors("glove-6b-50d", 1000)
    assert glove.words[:4] == ("the", ",", ".", "of") and glove.vectors.shape == (1000, 50)
    assert glove.vectors.dtype == np.float32 and np.isfinite(glove.vectors).all()
    assert "walks" in load_word_vectors("glove-6b-50d", 20_000).words


def test_unknown_vectors_and_bad_limits_are_refused():
    with pytest.raises(ConfigError, match="word vectors must be one of glove-6b-50d, got 'word2vec'"):
        load_word_vectors("word2vec", 10)
    with pytest.raises(ConfigError, match="limit must be a whole number >= 1, got 0"):
        load_word_vectors("glove-6b-50d", 0)


def test_the_input_vocabulary_keeps_the_training_words_ids_and_adds_the_vectors_words():
    vocab = Vocabulary(["PAD", "SOS", "EOS", "UNK", "walks", "persn"])
    extended = input_vocabulary(vocab, VECTORS)
    assert extended.words == [*vocab.words, "the", "strolls"]
    assert extended.encode(["persn", "strolls", "ambles"]) == [1, 5, 7, 3, 2]


def test_each_id_gets_its_words_vector_and_zeros_where_there_is_none():
    vocab = input_vocabulary(Vocabulary(["PAD", "SOS", "EOS", "UNK", "walks", "persn"]), VECTORS)
    table, found = vector_table(vocab, VECTORS)
    assert found.tolist() == [False, False, False, False, True, False, True, True]
    np.testing.assert_array_equal(table[4], [0, 1])
    np.testing.assert_array_equal(table[7], [0, 2])
    np.testing.assert_array_equal(table[5], [0, 0])
