"""How much meaning can pretrained word vectors carry from the training words to the words the
corpus never wrote? The ceiling of frozen vectors, without any model: each word of a sentence that
the training vocabulary does not hold is replaced by its nearest training word (cosine of the
vectors), and the grammar's reader names the kind of the sentence so rewritten.

    python -m m2l_l2m.research.vector_neighbours L2M_RUN [paraphrases|kitml] [VECTORS] [LIMIT]

A model that reads a new word only through its vector (``model.net.word_vectors``, frozen) sees at
best what its nearest training words mean; if the rewritten sentences name the wrong kind, the
vectors, not the model, fall short.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np


def nearest_training_words(training: list[str], words: list[str], vectors: Any) -> dict[str, str]:
    """Each of ``words`` that has a vector -> the training word with the most similar vector (cosine)."""
    index = {w: i for i, w in enumerate(vectors.words)}
    unit = vectors.vectors / np.linalg.norm(vectors.vectors, axis=1, keepdims=True).clip(min=1e-8)
    held = [w for w in training if w in index]
    table = unit[[index[w] for w in held]]
    return {w: held[int(np.argmax(table @ unit[index[w]]))] for w in words if w in index}


def rewritten_kinds(entries: list[dict[str, Any]], training: list[str], vectors: Any) -> dict[str, Any]:
    """Each entry's ``text`` with its new words replaced by their nearest training words, read by the
    grammar's reader: ``{"n", "read", "mean_over_kinds", "per_kind", "rows": [{"text", "rewritten",
    "kind", "read"}]}`` (``read``: the share whose rewritten sentence names the entry's kind)."""
    from m2l_l2m.data.synthetic.language import attributes
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.research.paraphrases import kind_shares

    known = set(training)
    new = sorted({t for e in entries for t in tokenize(e["text"]) if t not in known})
    nearest = nearest_training_words(training, new, vectors)
    rows = []
    for entry in entries:
        rewritten = " ".join(nearest.get(t, t) if t not in known else t for t in tokenize(entry["text"]))
        rows.append({"text": entry["text"], "rewritten": rewritten, "kind": entry["kind"],
                     "read": attributes(rewritten)["kind"]})  # fmt: skip
    share, mean_over_kinds, per_kind = kind_shares(rows, "read")
    return {"n": len(rows), "read": share, "mean_over_kinds": mean_over_kinds, "per_kind": per_kind, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.word_vectors import load_word_vectors
    from m2l_l2m.lit.loading import load_module
    from m2l_l2m.research.kitml_captions import FIXTURE as KITML
    from m2l_l2m.research.paraphrases import FIXTURE as PARAPHRASES
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.vector_neighbours L2M_RUN [paraphrases|kitml] [VECTORS] [LIMIT]"
    args = parse_arguments(argv, usage, (1, 4))
    if args is None:
        return 2
    defaults = ["", "paraphrases", "glove-6b-50d", "200000"]
    run, which, name, limit = [*args.positional, *defaults[len(args.positional) :]]
    module = load_module(resolve_checkpoint_path(run), "l2m")
    training = module.vocab.words[: module.trained_words]
    if which == "kitml":
        entries = [r for r in json.loads(KITML.read_text())["captions"] if "kind" in r]
    else:
        entries = json.loads(PARAPHRASES.read_text())
    result = rewritten_kinds(entries, training, load_word_vectors(name, int(limit)))
    for row in result["rows"]:
        mark = "ok " if row["read"] == row["kind"] else "-- "
        print(f"{mark}{row['kind']:>10} read {str(row['read']):>10} | {row['text']} -> {row['rewritten']}")
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
