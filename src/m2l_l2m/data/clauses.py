"""A sentence of several steps cut into one clause per step, for the models' input ("a person walks
forward and then turns around" -> "a person walks forward", "a person turns around").

The input's own reader, written apart from the description reader that scores the models
(:func:`m2l_l2m.data.synthetic.language.read_steps` finds steps by the words of the corpus's kinds;
this one never looks at a kind): a clause ends at a connective ("and", "then", "afterwards",
"finally", "after X-ing ..."), and at a word that opens a clause in the training sentences
(:func:`learn_openers`: the word after a sentence's subject, "kicks", "is", "gets", ...) where it
follows the clause's own verb, which is how "X, Y and Z" reads once its comma is gone (the
tokens carry no punctuation). "and stops" and "and then stands still" stay with their clause.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence

CONNECTIVES = frozenset({"and", "then", "afterwards", "finally", "next", "later", "subsequently", "thereafter"})
"""Words that join steps; a run of them between two clauses is dropped ("and then", "and finally")."""
ORDINALS = frozenset({"first", "firstly", "initially"})
"""Words that mark a sentence's first step ("the person first jumps, then ..."), dropped."""
STOP_TAILS: tuple[tuple[str, ...], ...] = (
    ("stops",), ("stands", "still"), ("stand", "still"), ("comes", "to", "a", "stop"), ("halts",), ("rests",),
)  # fmt: skip
"""What may follow "and" (or "and then") at a clause's end without being a step of its own."""
PRONOUNS = frozenset({"someone", "somebody", "he", "she", "they", "it", "person", "human"})
ARTICLES = frozenset({"a", "an", "the", "this", "that"})
NOUNS = frozenset({"person", "man", "woman", "human", "subject", "individual", "guy", "lady", "figure", "boy",
                   "girl", "child", "actor", "people", "performer"})  # fmt: skip
DEFAULT_SUBJECT = ("a", "person")
OPENER_SHARE = 0.9
"""A word opens clauses when at least this share of its uses in training sentences is right after the subject."""
OPENER_MIN_COUNT = 5


def subject_length(tokens: Sequence[str], at: int = 0) -> int:
    """The number of tokens of the subject phrase that starts at ``at`` ("a person", "someone"), 0 if none."""
    if at < len(tokens) and tokens[at] in PRONOUNS:
        return 1
    if at + 1 < len(tokens) and tokens[at] in ARTICLES and tokens[at + 1] in NOUNS:
        return 2
    return 0


def _stop_tail(tokens: Sequence[str], at: int) -> bool:
    """Whether ``tokens[at:]`` (after "and", maybe "then") is one of :data:`STOP_TAILS` and nothing more."""
    rest = tuple(tokens[at + 1 :] if at < len(tokens) and tokens[at] == "then" else tokens[at:])
    return rest in STOP_TAILS


def learn_openers(sentences: Iterable[Sequence[str]]) -> frozenset[str]:
    """The words that open a clause in tokenised training sentences: the word right after a
    clause's subject (or after "first"), the clauses cut at connectives alone, where at least
    :data:`OPENER_SHARE` of the word's uses are there and it is used at least
    :data:`OPENER_MIN_COUNT` times."""
    there: Counter[str] = Counter()
    anywhere: Counter[str] = Counter()
    for tokens in sentences:
        anywhere.update(tokens)
        for start, end in _cut_points(tokens, frozenset()):
            at = start + subject_length(tokens, start)
            while at < end and tokens[at] in ORDINALS:
                at += 1
            if at < end:
                there[tokens[at]] += 1
    return frozenset(
        w for w, n in there.items()
        if n >= OPENER_MIN_COUNT and n >= OPENER_SHARE * anywhere[w] and w not in CONNECTIVES and w != "after"
    )  # fmt: skip


def _cut_points(tokens: Sequence[str], openers: frozenset[str]) -> list[tuple[int, int]]:
    """(start, end) of each clause's tokens, connectives and ordinals left in place."""
    clauses, start, i, verb_seen = [], 0, 0, False
    if tokens and tokens[0] == "after":  # "after walking forward a woman turns": the first clause ends at the subject
        end = next((j for j in range(2, len(tokens)) if subject_length(tokens, j)), len(tokens))
        clauses.append((0, end))
        start = i = end
    i += subject_length(tokens, i)
    while i < len(tokens):
        word = tokens[i]
        if word in CONNECTIVES and not (word == "and" and _stop_tail(tokens, i + 1)):
            if i > start:
                clauses.append((start, i))
            while i < len(tokens) and tokens[i] in CONNECTIVES:
                i += 1
            start, verb_seen = i, False
            i += subject_length(tokens, i)
            continue
        if word in openers and verb_seen and tokens[i - 1] not in ORDINALS:
            clauses.append((start, i))
            start = i
        if word not in ORDINALS:
            verb_seen = True
        if word == "and" and _stop_tail(tokens, i + 1):
            break  # the stop tail ends the clause; nothing follows it
        i += 1
    if start < len(tokens):
        clauses.append((start, len(tokens)))
    return clauses


def split_clauses(tokens: Sequence[str], openers: Iterable[str] = ()) -> list[list[str]]:
    """One sentence's tokens cut into a clause per step, each a sentence of its own: connectives,
    "after" and ordinals dropped, the sentence's subject ("a person" if it names none) put before a
    clause without one, and "is" before a clause that opens with a gerund ("after turning left, ...").

    >>> split_clauses("a man walks forward and then turns around".split())
    [['a', 'man', 'walks', 'forward'], ['a', 'man', 'turns', 'around']]
    >>> split_clauses("someone jogs and stops".split())
    [['someone', 'jogs', 'and', 'stops']]
    """
    tokens = list(tokens)
    subject = next(
        (tokens[i : i + n] for i in range(len(tokens)) if (n := subject_length(tokens, i))), list(DEFAULT_SUBJECT)
    )
    clauses = []
    for start, end in _cut_points(tokens, frozenset(openers)):
        words = [w for w in tokens[start:end] if w not in ORDINALS]
        if words and words[0] == "after":
            words = words[1:]
        if not words:
            continue
        if not subject_length(words):
            words = [*subject, *(["is"] if words[0].endswith("ing") else []), *words]
        clauses.append(words)
    return clauses or [tokens]
