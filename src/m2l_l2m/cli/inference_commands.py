"""``m2l generate``, ``m2l describe`` and ``m2l render``: use trained models on sentences and motion
files, and look at motions."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from pathlib import Path

from m2l_l2m.cli.console import interactive, progress, warn
from m2l_l2m.errors import UsageError

MAX_SIDE_BY_SIDE = 10


def cmd_generate(args: argparse.Namespace) -> int:
    import torch

    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.mmm import write_mmm
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.decoding.generate import to_mmm, to_radians
    from m2l_l2m.lit.loading import load_module

    ckpt = resolve_checkpoint_path(args.ckpt)
    tokens = tokenize(args.sentence)
    if not tokens:
        raise UsageError(f"the sentence {args.sentence!r} has no words after normalisation")
    module = load_module(ckpt, "l2m")
    describer = load_module(resolve_checkpoint_path(args.describe), "m2l") if args.describe else None
    if args.word_lexicon is not None:
        module.use_word_lexicon(args.word_lexicon)
    by_vector, unknown = module.word_reading(tokens)
    read_as = module.lexicon_reading(tokens)
    if read_as:
        warn("read through WordNet (not in training): " + ", ".join(f"{w} as {t}" for w, t in read_as.items()))
    if by_vector:
        warn(f"read by their word vectors only (not in training): {', '.join(by_vector)}")
    if unknown:
        warn(f"not in the vocabulary, encoded as UNK: {', '.join(unknown)}")
    clauses = module.clauses(tokens) if hasattr(module, "clauses") else [tokens]
    if len(clauses) > 1:
        print(f"{len(clauses)} steps, a motion each, joined: " + " | ".join(" ".join(c) for c in clauses))
    ids = torch.tensor([module.vocab.encode(tokens)])
    lengths = torch.tensor([ids.shape[1]])
    settings = {"width": args.width, "seed": args.seed, "max_length": args.max_length}
    if describer is not None:
        result, described = module.generate_and_describe(ids, lengths, describer, **settings)
        descriptions = [d.text for d in described[0]]
    else:
        result, descriptions = module.generate(ids, lengths, **settings), None
    out = Path(args.out or f"outputs/generated/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    out.mkdir(parents=True, exist_ok=True)
    motions, titles = [], []
    for k in range(result.frames.shape[1]):
        length = int(result.lengths[0, k])
        motion = to_mmm(to_radians(result.frames[0, k], max(length, 1), module.norm), module.layout)
        path = out / f"rank{k + 1}_mmm.xml"
        write_mmm(motion, path)
        score = float(result.scores[0, k])
        said = f': "{descriptions[k]}"' if descriptions else ""
        print(f"{k + 1}. log p = {score:.1f}, {length / 10:.1f} s -> {path}{said}")
        motions.append(motion)
        titles.append(f"{k + 1}. log p {score:.0f}" + (f"\n{descriptions[k]}" if descriptions else ""))
    if args.render:
        from m2l_l2m.analysis.render import clip_from_mmm, render_animation

        gif = render_animation([clip_from_mmm(m, t) for m, t in zip(motions, titles)], out / "ranks.gif")
        print(f"wrote {gif}")
    return 0


WINDOW_BATCHES = 8  # m2l describe batches the motions of a window of this many batches by length


def cmd_describe(args: argparse.Namespace) -> int:
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.inputs import iter_motion_inputs
    from m2l_l2m.data.kitml import SkippedRecord
    from m2l_l2m.lit.loading import load_module

    if args.batch_size < 1:
        raise UsageError(f"--batch-size must be at least 1, got {args.batch_size}")
    module = load_module(resolve_checkpoint_path(args.ckpt), "m2l")
    skipped: list[SkippedRecord] = []
    inputs = iter_motion_inputs(args.input, ids=args.id or None, on_error=args.on_error, skipped=skipped)
    bar = progress("describing") if interactive() and not args.json else None
    task = bar.add_task("motions", total=None) if bar else None
    if bar:
        bar.start()
    try:
        results = _describe_inputs(
            module, inputs, args, skipped, (lambda: bar.update(task, advance=1)) if bar else None
        )
    finally:
        if bar:
            bar.stop()
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for r in results:
            print(f"{r['id']} ({r['file']})")
            for k, d in enumerate(r["descriptions"], start=1):
                print(f"  {k}. {d['text']}   (log p {d['log_prob']:.2f})")
    for s in skipped:
        warn(f"skipped {s.id}: {s.reason}")
    return 0


def _describe_inputs(module, inputs, args: argparse.Namespace, skipped: list, advance) -> list[dict]:  # noqa: ANN001
    """The ranked descriptions of each readable input motion, decoded in windows of
    ``WINDOW_BATCHES`` batches; an unreadable one is skipped (counted in ``skipped``) or raises, as
    ``--on-error`` says; one longer than the training motions gets a warning."""
    import torch

    from m2l_l2m.data.errors import DataFormatError
    from m2l_l2m.data.inputs import checkpoint_model_input
    from m2l_l2m.data.kitml import SkippedRecord

    state = module.hparams.data_state
    longest = float(state["data_config"].get("max_duration", 30.0))
    results: list[dict] = []
    batch: list[tuple] = []

    def flush() -> None:
        ranked = module.describe_many([torch.from_numpy(x) for _, x in batch], args.batch_size, width=args.width,
                                      max_length=args.max_length)  # fmt: skip
        for (item, _), descriptions in zip(batch, ranked):
            described = [{"text": d.text, "log_prob": round(d.log_prob, 4)} for d in descriptions]
            results.append({"id": item.id, "file": item.file, "descriptions": described})
        batch.clear()

    with torch.no_grad():
        for item in inputs:
            try:
                features = checkpoint_model_input(item, state, module.norm)
            except DataFormatError as err:
                if args.on_error == "raise":
                    raise
                skipped.append(SkippedRecord(item.id, err.file, str(err)))
                continue
            if item.motion.duration > longest:
                warn(f"{item.file}: {item.motion.duration:.1f} s is longer than the motions the model was trained "
                     f"on (at most {longest:g} s); its descriptions may be poor")  # fmt: skip
            batch.append((item, features))
            if len(batch) == args.batch_size * WINDOW_BATCHES:
                flush()
            if advance is not None:
                advance()
        if batch:
            flush()
    return results


def cmd_render(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.render import clip_from_mmm, render_animation, render_filmstrip
    from m2l_l2m.data.inputs import iter_motion_inputs

    items = [
        item
        for path in args.inputs
        for item in iter_motion_inputs(path, ids=None if path.lower().endswith(".xml") else args.id or None)
    ]
    if len(items) > MAX_SIDE_BY_SIDE:
        raise UsageError(
            f"{len(items)} motions are too many to draw side by side (at most {MAX_SIDE_BY_SIDE}); pick some with --id"
        )
    titles: Sequence[str] = args.titles or [item.id for item in items]
    if len(titles) != len(items):
        raise UsageError(f"--titles gives {len(titles)} title(s) for {len(items)} motion(s)")
    clips = [clip_from_mmm(item.motion, title) for item, title in zip(items, titles)]
    started = time.perf_counter()
    if args.strip:
        out = render_filmstrip(clips, args.out, frames=args.strip)
    else:
        out = render_animation(clips, args.out, fps=args.fps)
    print(f"wrote {out} ({len(clips)} motion(s), {time.perf_counter() - started:.1f} s)")
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``generate``, ``describe`` and ``render`` to the ``m2l`` parser."""
    gen = commands.add_parser("generate", help="ranked motions (MMM XML, 100 Hz) for a sentence")
    gen.add_argument("ckpt", help="a language-to-motion checkpoint, or its run folder")
    gen.add_argument("sentence")
    gen.add_argument("--out", default=None, help="folder for rank<k>_mmm.xml (default outputs/generated/<time>)")
    gen.add_argument("--width", type=int, default=None, help="beam width (default: the checkpoint's)")
    gen.add_argument("--max-length", type=int, default=None,
                     help="the mixture-density model: steps at 10 Hz; the token model: tokens of 0.2 s "
                          "(default: the checkpoint's)")  # fmt: skip
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--render", action="store_true", help="also write ranks.gif: the ranked motions side by side")
    gen.add_argument(
        "--describe",
        default=None,
        metavar="M2L_CKPT",
        help="describe each generated motion with this motion-to-language checkpoint (the round trip)",
    )
    gen.add_argument("--word-lexicon", default=None, choices=("wordnet", "none"),
                     help="wordnet: read words outside the training words as the training word WordNet puts "
                          "nearest; none: as they are (default: the checkpoint's model.word_lexicon)")  # fmt: skip
    gen.set_defaults(func=cmd_generate)

    describe = commands.add_parser(
        "describe", help="ranked descriptions of motion files with a motion-to-language model"
    )
    describe.add_argument("ckpt", help="a motion-to-language checkpoint, or its run folder")
    describe.add_argument("input", help="an MMM file, or a KIT-ML release folder or zip (every motion in it)")
    describe.add_argument("--id", action="append", default=[], help="only this motion ID of a release (repeatable)")
    describe.add_argument("--width", type=int, default=None, help="beam width (default: the checkpoint's)")
    describe.add_argument(
        "--max-length", type=int, default=None, help="words per description (default: the checkpoint's)"
    )
    describe.add_argument("--batch-size", type=int, default=128,
                          help=f"motions decoded together (by length, {WINDOW_BATCHES} batches at a time)")  # fmt: skip
    describe.add_argument(
        "--json", action="store_true", help='print [{"id", "file", "descriptions": [{"text", "log_prob"}, ...]}, ...]'
    )
    describe.add_argument(
        "--on-error",
        choices=("raise", "skip"),
        default="raise",
        help="on a broken motion of a release: stop, or skip it and list it at the end",
    )
    describe.set_defaults(func=cmd_describe)

    render = commands.add_parser("render", help="stick-figure animation (GIF, MP4) or filmstrip (PNG) of motions")
    render.add_argument("inputs", nargs="+", metavar="INPUT", help="MMM files or releases; drawn side by side")
    render.add_argument("--out", required=True, help="FILE.gif or FILE.mp4 (ffmpeg), or FILE.png with --strip")
    render.add_argument(
        "--fps", type=float, default=10.0, help="animation frames per second (motions play in real time)"
    )
    render.add_argument("--titles", nargs="+", default=None, help="one title per motion (default: the motion IDs)")
    render.add_argument("--id", action="append", default=[], help="only this motion ID of the releases (repeatable)")
    render.add_argument(
        "--strip", type=int, default=None, metavar="N", help="write a PNG filmstrip of N poses per motion"
    )
    render.set_defaults(func=cmd_render)
