"""Does a language-to-motion run write the steps its sentence names, in order? ``m2l-eval``'s
figures of the sentences of several steps (:mod:`m2l_l2m.evaluation.step_generation`) without the
round trip's describer: the rank-1 motion of each sentence of a motion of several steps of a split,
read by the step reader fit on the corpus's recorded training motions, against the steps the
sentence names; the recordings as the ceiling; the jerk at the step boundaries.

    python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT] [--misses] [KEY=VALUE ...]

``KEY=VALUE``: the generation's settings (``steps=sentence``, ``step_blend=0``, ...);
``--misses``: how the motions that miss do (more steps read, fewer, as many) and the first of them,
and whose the miss is: each clause written alone, as a sentence of its own, read by the step
reader as its one named step or not (``clause_wrong_alone``: the single-step generator's miss;
``clauses_right_alone``: the joining's; ``split_otherwise``: the splitter cut another number of
clauses than the sentence names steps).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any


def step_generation(
    run: str, split: str = "test", settings: dict[str, Any] | None = None, misses: bool = False
) -> dict[str, Any]:
    """``{"split", "seen"|"held_out": {"n", "generated", "recorded"}, "transitions": {...}}``
    (:func:`~m2l_l2m.evaluation.step_generation.step_generation_figures`); with ``misses`` also
    the generated motions read otherwise than their sentences, counted by how (:func:`miss_report`)."""
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.evaluation.step_generation import step_generation_figures
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    if settings:
        module.configure_generation(**settings)
    reader = train_step_reader(dm)
    sentences, texts = [], []
    for sentence, frames, lengths, text in generated_step_sentences(module, dm, split):
        n = max(int(lengths[0]), 1)
        sentences.append(replace(sentence, generated=frames[0, :n, :-1].cpu().numpy()))
        texts.append(text)
    figures = {"split": split, **step_generation_figures(reader, sentences)}
    if misses:
        reads = [reader.read(s.generated) for s in sentences]
        figures["misses"] = miss_report(sentences, reads)
        missed = [i for i, read in enumerate(reads) if read != sentences[i].named]
        pieces = clause_pieces(module, [texts[i] for i in missed])
        verdicts = [piece_verdict(reader, sentences[i].named, p) for i, p in zip(missed, pieces, strict=True)]
        figures["misses"]["whose"] = dict(Counter(verdicts))
    return figures


@dataclass
class StepGeneration:
    """One sentence of several steps of a split with a generator's W motions of it.

    :ivar sentence: the :class:`~m2l_l2m.evaluation.step_generation.StepSentence` (its recording).
    :ivar frames: [W, T, F+1] the generated motions; :ivar lengths: [W] their frames.
    :ivar joins: the frames where each step after the first begins in the rank-1 motion
        (``SampledBeamResult.joins``; ``[]`` where the generator writes one motion per sentence).
    :ivar boundaries: the frames (10 Hz) where each recorded step after the first begins.
    :ivar kinds: the recorded steps' kinds in order.
    """

    sentence: Any
    frames: Any
    lengths: Any
    text: str
    joins: list[int] = field(default_factory=list)
    boundaries: list[int] = field(default_factory=list)
    kinds: list[str] = field(default_factory=list)


def step_generations(module: Any, dm: Any, split: str) -> Iterator[StepGeneration]:
    """Each sentence of a motion of several steps of ``split`` that names two or more steps, with
    ``module``'s W generated motions of it (:class:`StepGeneration`)."""
    from m2l_l2m.evaluation.step_generation import step_sentence

    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    for batch in dm.eval_dataloader(split, "annotations", shard=False):
        result = module.generate(batch.words, batch.word_lengths)
        for i, motion_id in enumerate(batch.motion_ids):
            truth = dm.corpus.meta[position[motion_id]].get("synthetic")
            recorded = batch.motion[i, : int(batch.motion_lengths[i]), :-1].cpu().numpy()
            sentence = step_sentence(truth, batch.texts[i], recorded)
            if sentence is not None:
                joins = result.joins[i][0] if result.joins else []
                bounds = [round(step["span"][0] / dm.factor) for step in truth["steps"][1:]]
                kinds = [step["kind"] for step in truth["steps"]]
                frames, length = result.frames[i], result.lengths[i]
                yield StepGeneration(sentence, frames, length, batch.texts[i], joins, bounds, kinds)


def generated_step_sentences(module: Any, dm: Any, split: str) -> Iterator[tuple[Any, Any, Any, str]]:
    """Each sentence of a motion of several steps of ``split`` that names two or more steps, as a
    :class:`~m2l_l2m.evaluation.step_generation.StepSentence` (its recording, not its generation),
    with ``module``'s W generated motions of it: frames [W, T, F+1], lengths [W], and the text."""
    for item in step_generations(module, dm, split):
        yield item.sentence, item.frames, item.lengths, item.text


def clause_pieces(module: Any, texts: list[str]) -> list[list[Any]]:
    """Each text's clauses (the token model's own, :meth:`clauses`) written alone, each as a
    sentence of its own: per text the rank-1 motions [T, F] (numpy, rests kept) of its clauses in order."""
    from m2l_l2m.data.motion import pad_words
    from m2l_l2m.data.text import tokenize

    encoded, owners = [], []
    for t, text in enumerate(texts):
        for clause in module.clauses(tokenize(text)):
            encoded.append(module.vocab.encode(clause))
            owners.append(t)
    if not encoded:
        return []
    ids, lengths = pad_words(encoded)
    result = module.generate(ids, lengths, steps="sentence")
    pieces: list[list[Any]] = [[] for _ in texts]
    for c, owner in enumerate(owners):
        n = max(int(result.lengths[c, 0]), 1)
        pieces[owner].append(result.frames[c, 0, :n, :-1].cpu().numpy())
    return pieces


def piece_verdict(reader: Any, named: list[str], pieces: list[Any]) -> str:
    """Whose is a miss: ``split_otherwise`` (not one clause per named step), ``clause_wrong_alone``
    (a clause's motion alone does not read as its one named step) or ``clauses_right_alone``."""
    if len(pieces) != len(named):
        return "split_otherwise"
    right = all(reader.read(piece) == [kind] for piece, kind in zip(pieces, named, strict=True))
    return "clauses_right_alone" if right else "clause_wrong_alone"


def miss_report(sentences: list[Any], reads: list[list[str]], shown: int = 25) -> dict[str, Any]:
    """How the generated motions that do not read as their sentences' steps (``reads``, the step
    reader's reading of each sentence's generated motion) miss: fewer steps read, more, or as many
    in another order or of other kinds; and the first ``shown`` of them, the kinds named beside the
    kinds read."""
    tally = {"fewer": 0, "more": 0, "as_many": 0}
    examples = []
    for sentence, read in zip(sentences, reads, strict=True):
        if read == sentence.named:
            continue
        how = "fewer" if len(read) < len(sentence.named) else "more" if len(read) > len(sentence.named) else "as_many"
        tally[how] += 1
        if len(examples) < shown:
            examples.append({"named": ">".join(sentence.named), "read": ">".join(read), "held_out": sentence.held_out})
    return {**tally, "examples": examples}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.step_generation L2M_RUN [SPLIT] [--misses] [KEY=VALUE ...]"
    args = parse_arguments(argv, usage, (1, 2), flags=("--misses",), settings=True)
    if args is None:
        return 2
    figures = step_generation(*args.positional, settings=args.settings, misses="misses" in args.flags)
    print(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
