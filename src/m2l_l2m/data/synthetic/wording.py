"""What the synthetic annotator writes, as a set of words, and how much of other text it covers: the
share of a text's word tokens and of its verbs that the grammar writes (a measure of how far the
embedded corpus reads like KIT-ML's annotators)."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Set

import numpy as np

from m2l_l2m.data.synthetic.language import describe, describe_steps
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.synthetic.steps import sample_steps
from m2l_l2m.data.text import tokenize


@functools.lru_cache(maxsize=8)
def grammar_words(samples: int = 3000, seed: int = 0, wording: str = "grammar") -> frozenset[str]:
    """Every word the grammar writes in ``samples`` descriptions of one action and as many of
    several steps (tokenised as the corpus is), in ``wording`` (``grammar`` or ``annotators``);
    computed once per arguments (a few seconds)."""
    rng = np.random.default_rng(seed)
    written: set[str] = set()
    for _ in range(samples):
        spec = MotionSpec.sample(rng)
        written |= set(tokenize(describe(spec, rng, wording)))
        steps, angles = sample_steps(spec, rng)
        written |= set(tokenize(describe_steps(steps, rng, angles, wording)))
    return frozenset(written)


def writes_verb(lemma: str, words: Set[str]) -> bool:
    """Whether ``words`` hold the verb ``lemma`` in a form the grammar uses (walk: walk, walks,
    walking, walked; stop: stops, stopping; squat: squats, squatting)."""
    stem = lemma[:-1] if lemma.endswith("e") else lemma
    forms = {lemma, lemma + "s", lemma + "es", stem + "ing", stem + "ed", lemma + "d", lemma + lemma[-1] + "ing",
             lemma + lemma[-1] + "ed", lemma[:-1] + "ies" if lemma.endswith("y") else lemma}  # fmt: skip
    return bool(forms & words)


def wording_share(texts: Iterable[str], verbs: Iterable[Iterable[str]], words: Set[str]) -> dict[str, float | int]:
    """``{"tokens", "token_share", "verbs", "verb_share"}``: how many of the texts' word tokens are in
    ``words``, and how many of their verb lemmas ``words`` hold in some form (:func:`writes_verb`)."""
    tokens = [t for text in texts for t in tokenize(text)]
    lemmas = [v for group in verbs for v in group]
    share = lambda hits: round(float(np.mean(hits)), 4) if hits else 0.0  # noqa: E731
    return {"tokens": len(tokens), "token_share": share([t in words for t in tokens]),
            "verbs": len(lemmas), "verb_share": share([writes_verb(v, words) for v in lemmas])}  # fmt: skip
