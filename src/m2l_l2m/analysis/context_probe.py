"""Can a sentence's side or direction be read from its context vector, on sentences not trained on?
(``m2l analyze context-probe``.)

A logistic regression (scikit-learn) learns each word pair (left / right, forward / backward) per
kind from the training split's context vectors and is scored, by balanced accuracy, on another
split's. High on held-out sentences: the encoder hands the word on, so a decoder that ignores it
(``m2l analyze generation``'s mirror swap) loses it itself. Near 0.5: the encoder does not tell the
words apart in a way that generalises.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from m2l_l2m.analysis.oracle_gap import ATTRIBUTES, PAIRS

ALL_KINDS = "all kinds"


def probe_words(
    train: tuple[np.ndarray, Sequence[dict[str, Any]]], held_out: tuple[np.ndarray, Sequence[dict[str, Any]]],
    min_examples: int = 4, seed: int = 0,
) -> dict[str, dict[str, Any]]:  # fmt: skip
    """Per kind (and over all kinds) and word pair: balanced accuracy of a logistic regression on
    contexts [N, C] with their synthetic truths, fitted on ``train`` and scored on ``held_out``
    (and on ``train`` itself), with the examples' counts. Pairs with fewer than ``min_examples``
    examples of a word in either split are left out.
    """
    from sklearn.linear_model import LogisticRegression
    from sklearn.metrics import balanced_accuracy_score

    for contexts, truths in (train, held_out):
        if len(contexts) != len(truths):
            raise ValueError(f"{len(contexts)} contexts but {len(truths)} truths")
    out: dict[str, dict[str, Any]] = {}
    for attribute in ATTRIBUTES:
        for pair in PAIRS:
            kinds = sorted({t["kind"] for t in train[1] if t.get(attribute) in pair})
            for kind in [*kinds, ALL_KINDS]:
                splits = [_examples(contexts, truths, attribute, pair, kind) for contexts, truths in (train, held_out)]
                if any(min(int(y.sum()), int((~y).sum())) < min_examples for _, y in splits):
                    continue
                (x_fit, y_fit), (x_test, y_test) = splits
                classifier = LogisticRegression(max_iter=2000, random_state=seed).fit(x_fit, y_fit)
                out.setdefault(kind, {})[f"{pair[0]}/{pair[1]} ({attribute})"] = {
                    "attribute": attribute,
                    "held_out": round(float(balanced_accuracy_score(y_test, classifier.predict(x_test))), 3),
                    "train": round(float(balanced_accuracy_score(y_fit, classifier.predict(x_fit))), 3),
                    "examples": [len(y_fit), len(y_test)],
                }
    return out


def _examples(
    contexts: np.ndarray, truths: Sequence[dict[str, Any]], attribute: str, pair: tuple[str, str], kind: str
) -> tuple[np.ndarray, np.ndarray]:
    rows = [i for i, t in enumerate(truths) if t.get(attribute) in pair and kind in (ALL_KINDS, t["kind"])]
    return contexts[rows], np.array([truths[i][attribute] == pair[0] for i in rows], dtype=bool)


def probe_markdown(probes: dict[str, dict[str, Any]], title: str = "") -> str:
    lines = [f"# Context probe{': ' + title if title else ''}", "",
             "| kind | words | examples (train / held out) | balanced accuracy, held out | on train |",
             "|---|---|---|---:|---:|"]  # fmt: skip
    for kind, pairs in probes.items():
        for words, p in pairs.items():
            lines.append(f"| {kind} | {words} | {p['examples'][0]} / {p['examples'][1]} | {p['held_out']:.2f} | "
                         f"{p['train']:.2f} |")  # fmt: skip
    return "\n".join(lines) + "\n"
