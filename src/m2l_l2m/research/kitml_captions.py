"""Real KIT-ML captions as the test of language (``tests/fixtures/language/kitml_train_captions.json``:
246 captions of 107 train-split motions, labelled by hand): how much of their wording the synthetic
grammar writes (the share of their word tokens and of their verbs), how many name an action the
corpus has, and, given a language-to-motion run, how often the judge names the kind of the rank-1
motion of each caption of one action, per kind and as the mean over kinds.

    python -m m2l_l2m.research.kitml_captions [L2M_RUN] [--word-lexicon wordnet|none] [--captions dev] [--rows]

``--word-lexicon``: as :mod:`~m2l_l2m.research.paraphrases`. ``--captions dev``: the development set
(``kitml_train_captions_dev.json``: 165 captions of 67 other train-split motions, labelled the same
way, without the verbs' tags), on which the word lexicon's rules are chosen, so that the fixture
stays a test; it is judged only (its wording is not counted). ``--rows``: each judged caption on a
line (its reading, the judged kind, the clauses the token model cuts it into), as
:mod:`~m2l_l2m.research.paraphrases` prints its sentences; ``cut_into_clauses`` counts the
captions cut into more than one.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

FIXTURE = Path(__file__).resolve().parents[3] / "tests" / "fixtures" / "language" / "kitml_train_captions.json"
DEV_FIXTURE = FIXTURE.with_name("kitml_train_captions_dev.json")


def caption_wording(path: str | Path = FIXTURE) -> dict[str, Any]:
    """``{"captions", "motions", "kept" (one action of the corpus's kinds), "steps", "steps_read"
    (the captions of several steps whose labelled steps the grammar's reader of descriptions reads
    in order), "outside", "kinds": {kind: captions}, "wording": {"all", "kept"}: wording_share}``, and
    the same wording shares of the annotators' wording (``annotators_wording``, presets ``*_annotators``)."""
    from m2l_l2m.data.synthetic.language import read_steps
    from m2l_l2m.data.synthetic.wording import grammar_words, wording_share

    rows = json.loads(Path(path).read_text())["captions"]
    kept = [r for r in rows if "kind" in r]
    share = lambda group, words: wording_share([r["text"] for r in group], [r["verbs"] for r in group], words)  # noqa: E731
    spoken = [r for r in rows if not r.get("outside")]
    shares = {}
    for wording in ("grammar", "annotators"):
        words = grammar_words(wording=wording)
        shares[wording] = {"all": share(rows, words), "kept": share(spoken, words)}
    return {"captions": len(rows), "motions": len({r["id"] for r in rows}), "kept": len(kept),
            "steps": sum("steps" in r for r in rows),
            "steps_read": sum([s["kind"] for s in read_steps(r["text"])] == r["steps"] for r in rows if "steps" in r),
            "outside": sum(bool(r.get("outside")) for r in rows),
            "kinds": dict(Counter(r["kind"] for r in kept).most_common()),
            "wording": shares["grammar"], "annotators_wording": shares["annotators"]}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = ("python -m m2l_l2m.research.kitml_captions [L2M_RUN] [--word-lexicon wordnet|none] [--captions dev] "
             "[--rows]")  # fmt: skip
    options = {"--word-lexicon": (str, None), "--captions": (str, "test")}
    args = parse_arguments(argv, usage, (0, 1), flags=("--rows",), options=options)
    if args is None:
        return 2
    dev = args.options["captions"] == "dev"
    if args.options["captions"] not in ("dev", "test") or (dev and not args.positional):
        print(f"usage: {usage}\n--captions is dev or test (the default); dev needs L2M_RUN", file=sys.stderr)
        return 2
    out = {} if dev else caption_wording()
    if args.positional:
        from m2l_l2m.research.paraphrases import judge_sentences, load_reader, print_rows

        module, dm = load_reader(args.positional[0], args.options["word_lexicon"])
        rows = [r for r in json.loads((DEV_FIXTURE if dev else FIXTURE).read_text())["captions"] if "kind" in r]
        judged = judge_sentences(module, dm, rows)
        out["judge"] = {k: v for k, v in judged.items() if k != "rows"}
        out["judge"]["cut_into_clauses"] = sum(r["clauses"] > 1 for r in judged["rows"])
        if "rows" in args.flags:
            print_rows(judged["rows"])
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
