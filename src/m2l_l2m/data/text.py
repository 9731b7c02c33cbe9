"""Text preprocessing (paper section 3.2): normalisation, spelling fixes, tokens, the vocabulary."""

from __future__ import annotations

import json
import string
from collections import Counter
from collections.abc import Iterable, Sequence
from functools import lru_cache
from importlib import resources
from pathlib import Path

PAD, SOS, EOS, UNK = "PAD", "SOS", "EOS", "UNK"
SPECIAL_TOKENS: tuple[str, ...] = (PAD, SOS, EOS, UNK)
PAD_ID, SOS_ID, EOS_ID, UNK_ID = range(4)

# Apostrophes vanish ("person's" -> "persons"); every other punctuation mark separates words
# ("counter-clockwise" -> "counter clockwise", "walks,then" -> "walks then").
_APOSTROPHES = "'\u2019`"
_PUNCTUATION = "".join(c for c in string.punctuation if c not in _APOSTROPHES) + "\u2018\u201c\u201d\u2013\u2014"
_TRANSLATION = str.maketrans({**{c: "" for c in _APOSTROPHES}, **{c: " " for c in _PUNCTUATION}})


@lru_cache(maxsize=1)
def spelling_corrections() -> dict[str, str]:
    """The package's table of spelling corrections, misspelling -> correction."""
    text = resources.files("m2l_l2m.data").joinpath("resources/spelling.json").read_text(encoding="utf-8")
    return dict(json.loads(text)["corrections"])


def tokenize(sentence: str) -> list[str]:
    """Normalised word tokens: lower case, punctuation removed, spelling corrected, split on whitespace.

    >>> tokenize("A persn walks  FOWARD, then turns.")
    ['a', 'persn', 'walks', 'forward', 'then', 'turns']
    """
    corrections = spelling_corrections()
    words = sentence.lower().translate(_TRANSLATION).split()
    return [corrections.get(w, w) for w in words]


def normalize(sentence: str) -> str:
    """The normalised sentence as one string of space-separated tokens (the form BLEU compares)."""
    return " ".join(tokenize(sentence))


class Vocabulary:
    """Word <-> id mapping with ``PAD``=0, ``SOS``=1, ``EOS``=2, ``UNK``=3, then words by frequency."""

    def __init__(self, words: Sequence[str]) -> None:
        words = list(words)
        if tuple(words[: len(SPECIAL_TOKENS)]) != SPECIAL_TOKENS:
            raise ValueError(f"a vocabulary must start with {SPECIAL_TOKENS}, got {words[:4]}")
        if len(set(words)) != len(words):
            raise ValueError("a vocabulary must not list a word twice")
        self.words: list[str] = words
        self.index: dict[str, int] = {w: i for i, w in enumerate(words)}

    @classmethod
    def build(cls, sentences: Iterable[Sequence[str]], min_count: int = 1) -> Vocabulary:
        """From tokenised sentences: words seen at least ``min_count`` times, most frequent first
        (ties alphabetical, so the same data always gives the same ids)."""
        counts = Counter(w for s in sentences for w in s)
        kept = sorted(
            (w for w, c in counts.items() if c >= min_count and w not in SPECIAL_TOKENS),
            key=lambda w: (-counts[w], w),
        )
        return cls([*SPECIAL_TOKENS, *kept])

    def __len__(self) -> int:
        return len(self.words)

    def __contains__(self, word: str) -> bool:
        return word in self.index

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Vocabulary) and self.words == other.words

    def encode(self, tokens: Sequence[str], add_sos_eos: bool = True) -> list[int]:
        """Ids of the tokens (UNK for unknown ones), framed by SOS and EOS by default."""
        ids = [self.index.get(t, UNK_ID) for t in tokens]
        return [SOS_ID, *ids, EOS_ID] if add_sos_eos else ids

    def unknown(self, tokens: Sequence[str]) -> list[str]:
        """The tokens that this vocabulary does not hold."""
        return [t for t in tokens if t not in self.index]

    def decode(self, ids: Iterable[int]) -> list[str]:
        """Tokens of an id sequence: stops at the first EOS, drops SOS and PAD."""
        out = []
        for i in ids:
            i = int(i)
            if i == EOS_ID:
                break
            if i in (SOS_ID, PAD_ID):
                continue
            out.append(self.words[i])
        return out

    def to_json(self) -> str:
        return json.dumps({"words": self.words}, indent=0)

    @classmethod
    def from_json(cls, text: str) -> Vocabulary:
        return cls(json.loads(text)["words"])

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_json(), encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> Vocabulary:
        return cls.from_json(Path(path).read_text(encoding="utf-8"))


COUNT_NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
                 "nine": 9, "ten": 10}  # fmt: skip
"""Number words that name a count before "times" ("three times")."""
COUNT_ADVERBS = {"once": 1, "twice": 2, "thrice": 3, "couple": 2}  # "a couple of times"
TIMES_WORDS = ("times", "time", "successive", "consecutive", "repetitions", "repetition", "reps")
"""The words after a number that make it a count: "three times", "two successive squats", "4 reps"."""


def named_count(tokens: Sequence[str]) -> int | None:
    """How often a tokenised sentence says a motion repeats: "once", "twice", "thrice", "a couple",
    or a number word or digits before "times" (or "successive", "consecutive", "repetitions",
    "reps"); the first one from the left; None where it names none. The token model's count input
    reads this (:func:`count_lexicon`); the count figure reads sentences with its own reader.

    >>> named_count(tokenize("A person waves 3 times with the left hand"))
    3
    """
    for i, t in enumerate(tokens):
        if t in COUNT_ADVERBS:
            return COUNT_ADVERBS[t]
        if t in TIMES_WORDS and i > 0:
            value = _number(tokens[i - 1])
            if value is not None:
                return value
    return None


def _number(token: str) -> int | None:
    if token in COUNT_NUMBERS:
        return COUNT_NUMBERS[token]
    return int(token) if token.isdigit() and len(token) <= 3 else None


def is_count_word(word: str) -> bool:
    """Whether :func:`named_count` reads ``word`` (a number, a count adverb or a "times" word).

    >>> [is_count_word(w) for w in ("thrice", "4", "four", "repetitions", "walks")]
    [True, True, True, True, False]
    """
    return word in COUNT_ADVERBS or word in TIMES_WORDS or _number(word) is not None


def count_lexicon(vocabulary: Vocabulary) -> dict[str, dict[int, int] | list[int]]:
    """The ids of a vocabulary that :func:`named_count` reads: ``adverbs`` {id: count} ("twice"),
    ``numbers`` {id: value} ("three", "3") and ``times`` [ids], so that a model can find the count
    in word ids (:meth:`~m2l_l2m.models.l2m_tokens.TokenLanguageToMotion.named_counts`)."""
    index = vocabulary.index
    numbers = {i: v for w, i in index.items() if (v := _number(w)) is not None}
    return {"adverbs": {index[w]: v for w, v in COUNT_ADVERBS.items() if w in index}, "numbers": numbers,
            "times": [index[w] for w in TIMES_WORDS if w in index]}  # fmt: skip
