"""How often a sentence says a motion repeats, read for scoring: written on its own, so that the
count figure never reads a sentence through the code that feeds the token model its count input
(:func:`m2l_l2m.data.text.count_lexicon`); a test checks that the two share no code.

It reads "once", "twice", "thrice", "N times" and "N time" (N in digits or words up to twelve),
"N times in a row", "a couple of times", "N successive/consecutive ..." ("two successive squats"),
"N repetitions", and "takes N steps"; the first count from the left; None where a sentence names
none.
"""

from __future__ import annotations

import re

_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9,
          "ten": 10, "eleven": 11, "twelve": 12}  # fmt: skip
_ADVERBS = {"once": 1, "twice": 2, "thrice": 3}
_NUMBER = r"(\d{1,3}|" + "|".join(_WORDS) + r")"
_PATTERNS = (
    re.compile(r"\b(once|twice|thrice)\b"),
    re.compile(r"\ba couple of times\b"),
    re.compile(rf"\b{_NUMBER} (?:times?|repetitions?|reps)\b"),
    re.compile(rf"\b{_NUMBER} (?:successive|consecutive)\b"),
    re.compile(rf"\btakes? {_NUMBER} steps?\b"),
)


def read_count(sentence: str) -> int | None:
    """The count a sentence names (see the module doc), or None.

    >>> read_count("a person waves four times in a row"), read_count("someone does two successive squats")
    (4, 2)
    """
    text = " ".join(re.findall(r"[a-z0-9]+", sentence.lower()))
    found: list[tuple[int, int]] = []  # (position, count)
    for pattern in _PATTERNS:
        for match in pattern.finditer(text):
            found.append((match.start(), _value(match)))
    return min(found)[1] if found else None


def _value(match: re.Match[str]) -> int:
    if match.group(0) == "a couple of times":
        return 2
    word = match.group(1)
    if word in _ADVERBS:
        return _ADVERBS[word]
    return _WORDS[word] if word in _WORDS else int(word)
