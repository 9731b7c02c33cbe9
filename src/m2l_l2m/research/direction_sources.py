"""Where the round trip's directions come from: sentences that name a direction, and those that do not.

The round trip's direction score compares what the describer names with the *recorded* motion's
direction. A sentence that names none ("a person jumps") does not tell the generator which way the
recording went; for those the best a sentence-conditioned generator can do is the most common
direction of the kind (among the training sentences that name none), which this reports as their
ceiling, beside the score of the sentences that do name one.

    python -m m2l_l2m.research.direction_sources <l2m run> [<its m2l-eval folder>] [split]

The eval folder defaults to ``<run>/eval`` (its ``roundtrip.jsonl``). Synthetic corpus only (the
truths are the generator's).
"""

from __future__ import annotations

import json
import sys
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from m2l_l2m.data.synthetic.language import attributes
from m2l_l2m.errors import UsageError


def _share(hits: int, n: int) -> float | None:
    return hits / n if n else None


def direction_sources(
    rows: Iterable[Mapping[str, Any]], truths: Mapping[str, Mapping[str, Any]], split: str = "test"
) -> dict[str, Any]:
    """Rank-1 direction hits split by whether the sentence names a direction.

    :param rows: round-trip records (``roundtrip.jsonl``: ``id``, ``split``, ``sentence``, and
        ``roundtrip``, the ranked descriptions of the generated motions, best first).
    :param truths: {motion id: the generator's truth, with ``kind`` and ``direction``}.
    :return: ``named`` / ``silent``: {hits, n, share} over the rows of ``split`` whose rank-1
        description names a direction (as the round trip's score counts them); ``all``: the two
        together (the round trip's direction score); ``silent_ceiling``: the share of the silent
        rows whose recording went the kind's most common way among ``train``'s silent sentences;
        ``all_ceiling``: ``all`` with every named row right and the silent rows at that ceiling;
        both None where ``rows`` hold no ``train`` row (an evaluation of other splits only: no
        prior to guess from).
    """
    rows = list(rows)
    prior: dict[str, Counter] = defaultdict(Counter)
    for r in rows:
        truth = truths[r["id"]]
        if r["split"] == "train" and attributes(r["sentence"])["direction"] is None and truth.get("direction"):
            prior[truth["kind"]][truth["direction"]] += 1
    counts: Counter = Counter()
    for r in rows:
        truth = truths[r["id"]]
        named = attributes(r["roundtrip"][0]["text"])["direction"]
        if r["split"] != split or named is None:
            continue
        group = "silent" if attributes(r["sentence"])["direction"] is None else "named"
        counts[group, "n"] += 1
        counts[group, "hits"] += named == truth.get("direction")
        if group == "silent" and prior[truth["kind"]]:
            counts["silent", "prior_hits"] += prior[truth["kind"]].most_common(1)[0][0] == truth.get("direction")
    out: dict[str, Any] = {}
    for group in ("named", "silent"):
        hits, n = counts[group, "hits"], counts[group, "n"]
        out[group] = {"hits": hits, "n": n, "share": _share(hits, n)}
    n_all = counts["named", "n"] + counts["silent", "n"]
    hits_all = counts["named", "hits"] + counts["silent", "hits"]
    out["all"] = {"hits": hits_all, "n": n_all, "share": _share(hits_all, n_all)}
    has_prior = any(r["split"] == "train" for r in rows)
    out["silent_ceiling"] = _share(counts["silent", "prior_hits"], counts["silent", "n"]) if has_prior else None
    out["all_ceiling"] = _share(counts["named", "n"] + counts["silent", "prior_hits"], n_all) if has_prior else None
    return out


def run_truths(run: str) -> dict[str, Mapping[str, Any]]:
    """{motion id: synthetic truth} of the corpus a language-to-motion run was trained on."""
    from m2l_l2m.research.runs import load_generator

    _, dm = load_generator(run)
    truths = {m: dm.corpus.meta[i].get("synthetic") for i, m in enumerate(dm.corpus.motion_ids)}
    if any(t is None for t in truths.values()):
        raise UsageError("direction_sources needs the synthetic corpus: its motions carry their true directions")
    return truths


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    parsed = parse_arguments(argv, "python -m m2l_l2m.research.direction_sources L2M_RUN [EVAL_DIR] [SPLIT]", (1, 3))
    if parsed is None:
        return 2
    args = parsed.positional
    run = args[0]
    records = Path(args[1] if len(args) > 1 else Path(run) / "eval") / "roundtrip.jsonl"
    if not records.is_file():
        raise UsageError(f"{records}: no round-trip records (run m2l-eval on {run} with a describer first)")
    with records.open() as f:
        rows = [json.loads(line) for line in f if line.strip()]
    result = direction_sources(rows, run_truths(run), *(args[2:] or ["test"]))
    if result["silent_ceiling"] is None:
        print(f"{records}: no train rows, so no ceiling (evaluate with splits=[train,test] for it)", file=sys.stderr)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
