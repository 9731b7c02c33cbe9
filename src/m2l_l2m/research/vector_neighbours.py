"""How much meaning can pretrained word vectors, or the WordNet lexicon, carry from the training
words to the words the corpus never wrote? The ceiling without any model: each word of a sentence
that the training vocabulary does not hold is replaced by its nearest training word (cosine of the
vectors, or :class:`~m2l_l2m.data.lexicon.WordNetLexicon`'s nearest), and the grammar's reader
names the kind of the sentence so rewritten.

    python -m m2l_l2m.research.vector_neighbours L2M_RUN [paraphrases|dev|kitml|SET.json] [VECTORS] [LIMIT]
        [--word-lexicon wordnet]

``dev``: the paraphrases' development set (``paraphrases_dev.json``), on which the lexicon's rules
are chosen, so that the paraphrase set stays a test. ``--word-lexicon wordnet``: the lexicon's
nearest words instead of the vectors' (VECTORS and LIMIT are then not read). A model that reads a
new word only through its vector (``model.net.word_vectors``, frozen) sees at best what its nearest
training words mean; if the rewritten sentences name the wrong kind, the vectors, not the model,
fall short.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def nearest_training_words(training: list[str], words: list[str], vectors: Any) -> dict[str, str]:
    """Each of ``words`` that has a vector -> the training word with the most similar vector (cosine)."""
    index = {w: i for i, w in enumerate(vectors.words)}
    unit = vectors.vectors / np.linalg.norm(vectors.vectors, axis=1, keepdims=True).clip(min=1e-8)
    held = [w for w in training if w in index]
    table = unit[[index[w] for w in held]]
    return {w: held[int(np.argmax(table @ unit[index[w]]))] for w in words if w in index}


def lexicon_training_words(training: list[str], words: list[str], vocab: Any) -> dict[str, str]:
    """Each of ``words`` that ``vocab`` (a :class:`~m2l_l2m.data.lexicon.LexiconVocabulary` whose
    training words are ``training``) reads as another word -> that word, as the models read it."""
    read = {w: vocab.read_as(w) for w in words}
    return {w: near for w, near in read.items() if near != w}


def rewritten_kinds(
    entries: list[dict[str, Any]], training: list[str], vectors: Any,
    nearest_words: Callable[..., dict[str, str]] = nearest_training_words,
) -> dict[str, Any]:  # fmt: skip
    """Each entry's ``text`` with its new words replaced by their nearest training words
    (``nearest_words(training, new_words, vectors)``), read by the grammar's reader: ``{"n", "read",
    "mean_over_kinds", "per_kind", "rows": [{"text", "rewritten", "kind", "read"}]}`` (``read``: the
    share whose rewritten sentence names the entry's kind)."""
    from m2l_l2m.data.synthetic.language import attributes
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.research.paraphrases import kind_shares

    known = set(training)
    new = sorted({t for e in entries for t in tokenize(e["text"]) if t not in known})
    nearest = nearest_words(training, new, vectors)
    rows = []
    for entry in entries:
        rewritten = " ".join(nearest.get(t, t) if t not in known else t for t in tokenize(entry["text"]))
        rows.append({"text": entry["text"], "rewritten": rewritten, "kind": entry["kind"],
                     "read": attributes(rewritten)["kind"]})  # fmt: skip
    share, mean_over_kinds, per_kind = kind_shares(rows, "read")
    return {"n": len(rows), "read": share, "mean_over_kinds": mean_over_kinds, "per_kind": per_kind, "rows": rows}


def sentence_set(which: str) -> list[dict[str, Any]]:
    """The entries (``text``, ``kind``) of ``paraphrases``, ``dev`` (the paraphrases' development set),
    ``kitml`` (the KIT-ML train captions that name a kind) or a JSON file of such entries."""
    from m2l_l2m.research.kitml_captions import FIXTURE as KITML
    from m2l_l2m.research.paraphrases import DEV_FIXTURE, FIXTURE

    if which == "kitml":
        return [r for r in json.loads(KITML.read_text())["captions"] if "kind" in r]
    path = {"paraphrases": FIXTURE, "dev": DEV_FIXTURE}.get(which, Path(which))
    return json.loads(path.read_text())


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.word_vectors import load_word_vectors
    from m2l_l2m.lit.loading import load_module
    from m2l_l2m.research.runs import parse_arguments

    usage = ("python -m m2l_l2m.research.vector_neighbours L2M_RUN [paraphrases|dev|kitml|SET.json] [VECTORS] "
             "[LIMIT] [--word-lexicon wordnet]")  # fmt: skip
    args = parse_arguments(argv, usage, (1, 4), options={"--word-lexicon": (str, None)})
    if args is None:
        return 2
    defaults = ["", "paraphrases", "glove-6b-50d", "200000"]
    run, which, name, limit = [*args.positional, *defaults[len(args.positional) :]]
    module = load_module(resolve_checkpoint_path(run), "l2m")
    training = module.vocab.words[: module.trained_words]
    entries = sentence_set(which)
    if args.options["word_lexicon"] is not None:
        from m2l_l2m.data.lexicon import lexicon_vocabulary

        vocab = lexicon_vocabulary(module.vocab, module.trained_words, args.options["word_lexicon"])
        result = rewritten_kinds(entries, training, vocab, lexicon_training_words)
    else:
        result = rewritten_kinds(entries, training, load_word_vectors(name, int(limit)))
    for row in result["rows"]:
        mark = "ok " if row["read"] == row["kind"] else "-- "
        print(f"{mark}{row['kind']:>10} read {str(row['read']):>10} | {row['text']} -> {row['rewritten']}")
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
