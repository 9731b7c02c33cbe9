"""Does a language-to-motion run follow sentences in words the corpus never wrote? The paraphrase set
(``tests/fixtures/language/paraphrases.json``: 61 sentences, every kind, in verbs and phrasings the
synthetic grammar never writes, "strolls", "performs a squat", "gets shoved"), each generated once
and its rank-1 motion named by the independent judge (the random forest fit on the run's recorded
training motions); beside it the words the run's vocabulary does not know.

    python -m m2l_l2m.research.paraphrases L2M_RUN [PARAPHRASES.json] [--word-lexicon wordnet|none]

``--word-lexicon``: the run reads words outside its training words through that lexicon
(:mod:`~m2l_l2m.data.lexicon`), or through none, whatever it was trained with.

The share per kind and its mean over kinds; the grammar's own sentences of the same kinds are
``m2l-eval``'s judge figure.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

FIXTURE = Path(__file__).resolve().parents[3] / "tests" / "fixtures" / "language" / "paraphrases.json"
DEV_FIXTURE = FIXTURE.with_name("paraphrases_dev.json")
"""The paraphrases' development set: other verbs, on which the word lexicon's rules are chosen."""


def paraphrases(run: str, path: str | Path = FIXTURE, word_lexicon: str | None = None) -> dict[str, Any]:
    """``{"n", "judge", "mean_over_kinds", "per_kind": {kind: share}, "unknown_share" (of the words),
    "vector_share" (of the words read by their pretrained vectors only), "lexicon_share" (of the
    words read through the lexicon), "rows": [{"text", "kind", "judged", "unknown", "by_vector",
    "read_as"}]}``; ``word_lexicon``: given to the run (:func:`load_reader`)."""
    module, dm = load_reader(run, word_lexicon)
    return judge_sentences(module, dm, json.loads(Path(path).read_text()))


def load_reader(run: str, word_lexicon: str | None = None) -> tuple[Any, Any]:
    """:func:`~m2l_l2m.research.runs.load_generator`, the module then reading words outside its
    training words through ``word_lexicon`` where one is given (``none``: through none; its own
    setting where None)."""
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    if word_lexicon is not None:
        module.use_word_lexicon(word_lexicon)
    return module, dm


def judge_sentences(module: Any, dm: Any, entries: list[dict[str, Any]]) -> dict[str, Any]:
    """Each entry's ``text`` generated once by ``module``, its rank-1 motion named by the judge fit
    on ``dm``'s recorded training motions, against the entry's ``kind`` (:func:`paraphrases`'s dict)."""
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.evaluation.kind_judging import train_kind_judge

    judge = train_kind_judge(dm)
    rows, words, unknown_words, vector_words, lexicon_words = [], 0, 0, 0, 0
    for entry in entries:
        tokens = tokenize(entry["text"])
        vector_only, not_read = map(set, module.word_reading(tokens))
        unknown, by_vector = [t for t in tokens if t in not_read], [t for t in tokens if t in vector_only]
        read_as = module.lexicon_reading(tokens)
        words, unknown_words = words + len(tokens), unknown_words + len(unknown)
        vector_words, lexicon_words = vector_words + len(by_vector), lexicon_words + sum(t in read_as for t in tokens)
        ids = torch.tensor([module.vocab.encode(tokens)])
        with torch.no_grad():
            result = module.generate(ids, torch.tensor([ids.shape[1]]))
        n = max(int(result.lengths[0, 0]), 1)
        judged = judge.predict([result.frames[0, 0, :n, :-1].cpu().numpy()])[0]
        rows.append({"text": entry["text"], "kind": entry["kind"], "judged": judged, "unknown": unknown,
                     "by_vector": by_vector, "read_as": read_as, "clauses": clause_count(module, ids[0])})  # fmt: skip
    share, mean_over_kinds, per_kind = kind_shares(rows, "judged")
    return {"n": len(rows), "judge": share, "mean_over_kinds": mean_over_kinds, "per_kind": per_kind,
            "unknown_share": round(unknown_words / max(words, 1), 4),
            "vector_share": round(vector_words / max(words, 1), 4),
            "lexicon_share": round(lexicon_words / max(words, 1), 4), "rows": rows}  # fmt: skip


def clause_count(module: Any, ids: torch.Tensor) -> int:
    """How many clauses ``module`` writes the sentence of ``ids`` [L] in, after the words' reading:
    the token model's own :meth:`clauses` (1 for a model that writes every sentence whole)."""
    if not hasattr(module, "clauses"):
        return 1
    return len(module.clauses(module.vocab.decode(ids.tolist())))


def print_rows(rows: list[dict[str, Any]]) -> None:
    """One line per judged sentence: right or not, its kind, the judged kind, its words' reading."""
    for row in rows:
        mark = "ok " if row["judged"] == row["kind"] else "-- "
        unknown, by_vector = ", ".join(row["unknown"]), ", ".join(row["by_vector"])
        read_as = ", ".join(f"{w} as {t}" for w, t in row["read_as"].items())
        print(f"{mark}{row['kind']:>10} judged {row['judged']:>10} | {row['text']} | unknown: {unknown}"
              f" | by vector: {by_vector} | read: {read_as} | clauses: {row['clauses']}")  # fmt: skip


def kind_shares(rows: list[dict[str, Any]], named: str) -> tuple[float, float, dict[str, float]]:
    """How often ``row[named]`` is ``row["kind"]``: over all rows, as the mean of each kind's share,
    and per kind."""
    by_kind: dict[str, list[bool]] = defaultdict(list)
    for row in rows:
        by_kind[row["kind"]].append(row[named] == row["kind"])
    per_kind = {k: round(float(np.mean(v)), 3) for k, v in sorted(by_kind.items())}
    share = round(float(np.mean([r[named] == r["kind"] for r in rows])), 4)
    return share, round(float(np.mean(list(per_kind.values()))), 4), per_kind


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.paraphrases L2M_RUN [PARAPHRASES.json] [--word-lexicon wordnet|none]"
    args = parse_arguments(argv, usage, (1, 2), options={"--word-lexicon": (str, None)})
    if args is None:
        return 2
    result = paraphrases(*args.positional, word_lexicon=args.options["word_lexicon"])
    print_rows(result["rows"])
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
