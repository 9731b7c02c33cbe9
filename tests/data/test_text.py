import pytest

from m2l_l2m.data.text import (
    EOS_ID,
    PAD_ID,
    SOS_ID,
    UNK_ID,
    Vocabulary,
    normalize,
    spelling_corrections,
    tokenize,
)


def test_normalisation_lowercases_removes_punctuation_and_fixes_spelling():
    assert tokenize("A persons' arm, RAISED  (twise)!") == ["a", "persons", "arm", "raised", "twice"]
    assert normalize("  Someone walks FOWARD... then-turns ") == "someone walks forward then turns"
    assert normalize("He's walking") == "hes walking"


def test_spelling_table_is_loaded_from_the_package():
    table = spelling_corrections()
    assert table["foward"] == "forward"
    assert all(wrong != right for wrong, right in table.items())


def test_vocabulary_orders_by_frequency_then_alphabet_after_special_tokens():
    vocab = Vocabulary.build([["b", "a", "c"], ["a", "c"], ["a"]])
    assert vocab.words == ["PAD", "SOS", "EOS", "UNK", "a", "c", "b"]
    assert (PAD_ID, SOS_ID, EOS_ID, UNK_ID) == (0, 1, 2, 3)


def test_min_count_sends_rare_words_to_unk():
    vocab = Vocabulary.build([["a", "b"], ["a"]], min_count=2)
    assert vocab.encode(["a", "b"]) == [SOS_ID, 4, UNK_ID, EOS_ID]
    assert vocab.unknown(["a", "b", "z"]) == ["b", "z"]


def test_encode_decode_round_trip_and_json(tmp_path):
    vocab = Vocabulary.build([["a", "person", "walks"]])
    ids = vocab.encode(["a", "person", "walks"])
    assert ids[0] == SOS_ID and ids[-1] == EOS_ID
    assert vocab.decode(ids + [PAD_ID, PAD_ID]) == ["a", "person", "walks"]
    assert vocab.decode([SOS_ID, 4, EOS_ID, 5]) == ["a"]
    vocab.save(tmp_path / "vocab.json")
    assert Vocabulary.load(tmp_path / "vocab.json") == vocab


def test_vocabulary_rejects_bad_word_lists():
    with pytest.raises(ValueError, match="must start with"):
        Vocabulary(["a", "b"])
    with pytest.raises(ValueError, match="twice"):
        Vocabulary(["PAD", "SOS", "EOS", "UNK", "a", "a"])


def test_named_count_reads_adverbs_numbers_and_digits_before_times():
    from m2l_l2m.data.text import named_count, tokenize

    cases = {
        "A person waves 3 times with the left hand": 3,
        "someone jumps twice": 2,
        "he bows once, then five times": 1,  # the first from the left
        "a woman kicks four times": 4,
        "walks one time": 1,
        "a man waves": None,
        "three people walk": None,  # a number that does not count repetitions
        "the subject jumps times": None,
        "a man stomps a couple of times": 2,
        "someone does two successive squats": 2,
        "a person makes three consecutive jumps": 3,
        "a man jumps 5 reps": 5,
        "someone squats 3 repetitions": 3,
    }
    for sentence, expected in cases.items():
        assert named_count(tokenize(sentence)) == expected, sentence


def test_count_lexicon_names_the_ids_a_model_reads_counts_from():
    from m2l_l2m.data.text import Vocabulary, count_lexicon

    vocab = Vocabulary(["PAD", "SOS", "EOS", "UNK", "a", "twice", "three", "times", "3", "walks"])
    lexicon = count_lexicon(vocab)
    assert lexicon == {"adverbs": {5: 2}, "numbers": {6: 3, 8: 3}, "times": [7]}
