"""Counts in the forms annotators write ("3 times", "thrice", "a couple of times", "four times in a
row", "two successive squats", "4 repetitions"): does the token model's rank-1 motion repeat as
often as the sentence says?

    python -m m2l_l2m.research.count_forms L2M_TOKENS_RUN [COUNT_FORMS.json] [--word-lexicon wordnet|none]

The fixture (``tests/fixtures/language/count_forms.json``) gives each sentence its kind, count and
form. The cycle counter (fit on the run's recorded training motions, as ``m2l-eval`` fits it)
counts the rank-1 motion; the count wanted is what the scoring reader
(:func:`~m2l_l2m.evaluation.count_reading.read_count`) reads, never the model's own count input.
Beside it, per form, how often the model's count input finds the count at all (``input_reads``):
a form the input cannot read is left to the sentence encoder alone. And per form the rank-1
motion's length against the mean length of the recorded training motions of its kind and count
(``length_ratio``): a motion as long as one of fewer repetitions has no room for its count; and
how often the kind judge names the sentence's kind (``kind_right``): a count is read on the kind
the sentence names.
``--word-lexicon``: as :mod:`~m2l_l2m.research.paraphrases`.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

FIXTURE = Path(__file__).resolve().parents[3] / "tests" / "fixtures" / "language" / "count_forms.json"


def form_shares(rows: list[dict[str, Any]]) -> dict[str, dict[str, float | int]]:
    """Per form (in the order the rows first name them) and ``all``: ``n``, ``input_reads`` and
    ``repeats`` (shares of the rows whose ``input`` equals ``count`` and whose ``counted`` does),
    ``fewer`` and ``more`` (counted below or above the count; a motion the counter cannot count,
    None, is neither), ``read_repeats`` (``repeats`` over the rows whose input reads the count),
    ``length_ratio`` (the mean of the rows' ``frames`` over their ``recorded_frames`` where the rows
    have both) and ``kind_right`` (the share of rows whose ``judged`` kind is their ``kind``); each
    share None where it has no row."""
    groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[row["form"]].append(row)
    groups["all"] = list(rows)
    share = lambda hits: round(float(np.mean(hits)), 4) if hits else None  # noqa: E731
    return {form: {"n": len(g), "input_reads": share([r["input"] == r["count"] for r in g]),
                   "repeats": share([r["counted"] == r["count"] for r in g]),
                   "fewer": share([r["counted"] is not None and r["counted"] < r["count"] for r in g]),
                   "more": share([r["counted"] is not None and r["counted"] > r["count"] for r in g]),
                   "read_repeats": share([r["counted"] == r["count"] for r in g if r["input"] == r["count"]]),
                   "length_ratio": share([r["frames"] / r["recorded_frames"] for r in g if r.get("recorded_frames")]),
                   "kind_right": share([r["judged"] == r["kind"] for r in g if "judged" in r])}
            for form, g in groups.items()}  # fmt: skip


def recorded_lengths(dm: Any) -> dict[tuple[str, int], float]:
    """The mean length (10 Hz frames) of the training split's recorded motions of one action, per
    (kind, count) the synthetic meta names."""
    lengths: dict[tuple[str, int], list[float]] = defaultdict(list)
    for i in dm.corpus.splits["train"]:
        truth = dm.corpus.meta[i].get("synthetic") or {}
        if truth.get("count") and not truth.get("steps"):
            lengths[(str(truth["kind"]), int(truth["count"]))].append(dm.corpus.joints[i].shape[0] / dm.factor)
    return {key: float(np.mean(values)) for key, values in lengths.items()}


def count_forms(run: str, path: str | Path = FIXTURE, word_lexicon: str | None = None) -> dict[str, Any]:
    """``{"forms": form_shares, "rows": [{"text", "form", "kind", "count", "input", "counted",
    "frames", "recorded_frames", "judged"}]}`` (``recorded_frames``: :func:`recorded_lengths`, None
    where the training split has no motion of that kind and count; ``judged``: the kind judge's kind);
    ``word_lexicon``: given to the run where not None."""
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.evaluation.count_reading import read_count
    from m2l_l2m.evaluation.kind_judging import train_kind_judge
    from m2l_l2m.research.runs import load_synthetic_run

    module, dm, counter = load_synthetic_run(run)
    expected, judge = recorded_lengths(dm), train_kind_judge(dm)
    if word_lexicon is not None:
        module.use_word_lexicon(word_lexicon)
    rows = []
    for entry in json.loads(Path(path).read_text()):
        wanted = read_count(entry["text"])
        if wanted != entry["count"]:
            raise ValueError(f"{path}: {entry['text']!r} names {entry['count']}, the scoring reader reads {wanted}")
        ids = torch.tensor([module.vocab.encode(tokenize(entry["text"]))])
        with torch.no_grad():
            result = module.generate(ids, torch.tensor([ids.shape[1]]))
            named = int(module.model.named_counts(ids)[0]) if module.model.cfg.count_input else 0
        n = max(int(result.lengths[0, 0]), 1)
        motion = result.frames[0, 0, :n, :-1].cpu().numpy()
        counted = counter.count(motion, entry["kind"])
        rows.append({"text": entry["text"], "form": entry["form"], "kind": entry["kind"], "count": wanted,
                     "input": named or None, "counted": counted, "frames": n, "judged": judge.predict([motion])[0],
                     "recorded_frames": expected.get((entry["kind"], wanted))})  # fmt: skip
    return {"forms": form_shares(rows), "rows": rows}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.count_forms L2M_TOKENS_RUN [COUNT_FORMS.json] [--word-lexicon wordnet|none]"
    args = parse_arguments(argv, usage, (1, 2), options={"--word-lexicon": (str, None)})
    if args is None:
        return 2
    result = count_forms(*args.positional, word_lexicon=args.options["word_lexicon"])
    for row in result["rows"]:
        mark = "ok " if row["counted"] == row["count"] else "-- "
        length = f"{row['frames']} frames (recorded {row['recorded_frames'] or float('nan'):.0f})"
        print(
            f"{mark}{row['count']} counted {row['counted']} (input {row['input']}), {length}, judged "
            f"{row['judged']} | {row['text']}"
        )
    print(json.dumps(result["forms"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
