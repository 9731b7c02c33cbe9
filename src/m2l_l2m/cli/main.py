"""The plain ``m2l`` command: corpora (``data stats|synth|prepare``), ``generate``, pictures
(``analyze tsne|curves|generation``), ``sweep summary`` and benchmarks (``bench decode|generate``)."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from m2l_l2m.data.errors import DataFormatError


def _progress(description: str):  # noqa: ANN202
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn(description), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
        transient=True, console=_console(stderr=True),
    )  # fmt: skip


def _console(stderr: bool = False):  # noqa: ANN202
    from rich.console import Console

    return Console(stderr=stderr)


def cmd_data_stats(args: argparse.Namespace) -> int:
    from m2l_l2m.data.kitml import SkippedRecord, iter_release
    from m2l_l2m.data.stats import STAT_KEYS, MotionSummary, before_after

    skipped: list[SkippedRecord] = []
    summaries = []
    quiet = args.json or not sys.stderr.isatty()
    bar = None if quiet else _progress(f"reading {Path(args.path).name}")
    task = bar.add_task("records", total=None) if bar else None
    if bar:
        bar.start()
    try:
        for record in iter_release(
            args.path,
            on_error=args.on_error,
            skipped=skipped,
            progress=(lambda d, t: bar.update(task, completed=d, total=t)) if bar else None,
        ):
            summaries.append(MotionSummary.of(record.id, record.motion.duration, record.annotations))
    finally:
        if bar:
            bar.stop()
    result = before_after(summaries, args.max_duration, args.min_annotations)
    result["skipped"] = [{"id": s.id, "file": s.file, "reason": s.reason} for s in skipped]
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    from rich.table import Table

    table = Table(title=f"{args.path}", caption=f"filter: duration < {args.max_duration:g} s, "
                  f">= {args.min_annotations} annotation(s); words and vocabulary after normalisation")  # fmt: skip
    table.add_column("")
    for key in STAT_KEYS:
        table.add_column(key, justify="right")
    for when in ("before", "after"):
        table.add_row(when, *[f"{result[when][k]:,}" for k in STAT_KEYS])
    console = _console()
    console.print(table)
    if skipped:
        console.print(f"[yellow]skipped {len(skipped)} record(s):[/yellow]")
        for s in skipped:
            console.print(f"  {s.id}: {s.reason}", markup=False, highlight=False)
    return 0


def cmd_data_synth(args: argparse.Namespace) -> int:
    from m2l_l2m.data.synthetic.release import check_arguments, generate_release

    check_arguments(args.preset, args.seed)
    started = time.perf_counter()
    bar = _progress(f"synth {args.preset}") if sys.stderr.isatty() else None
    task = bar.add_task("records", total=None) if bar else None
    if bar:
        bar.start()
    try:
        out = generate_release(
            args.preset,
            args.seed,
            args.out,
            as_zip=args.zip,
            force=args.force,
            workers=args.workers,
            progress=(lambda d, t: bar.update(task, completed=d, total=t)) if bar else None,
        )
    finally:
        if bar:
            bar.stop()
    seconds = time.perf_counter() - started
    size = out.stat().st_size if out.is_file() else sum(p.stat().st_size for p in out.iterdir())
    print(f"wrote {out} ({size / 2**20:.1f} MiB) in {seconds:.1f} s")
    if args.plot:
        from m2l_l2m.data.synthetic.plots import plot_kinds

        written = plot_kinds(out, args.plot_dir)
        print(f"wrote {len(written)} plots to {args.plot_dir}")
    return 0


def cmd_data_prepare(args: argparse.Namespace) -> int:
    from m2l_l2m.data.corpus import CorpusConfig, prepare_corpus
    from m2l_l2m.data.synthetic.release import ensure_release

    path = args.path or str(ensure_release(args.preset, args.seed, args.data_root))
    config = CorpusConfig(path=path, on_error=args.on_error, split_ids=args.split_ids)
    started = time.perf_counter()
    corpus = prepare_corpus(config, args.cache_dir, progress=sys.stderr.isatty())
    seconds = time.perf_counter() - started
    sizes = " / ".join(f"{name} {len(ids)}" for name, ids in corpus.splits.items())
    print(f"{path}: {len(corpus.motion_ids)} motions ({sizes}), vocabulary {len(corpus.vocab)}, "
          f"{len(corpus.skipped)} skipped; {seconds:.2f} s")  # fmt: skip
    return 0


def cmd_bench_decode(args: argparse.Namespace) -> int:
    from m2l_l2m.cli.bench import bench_decode, print_bench

    result = bench_decode(
        batch=args.batch, beam=args.beam, steps=args.steps, max_length=args.max_length,
        reference_items=args.reference_items, threads=args.threads,
    )  # fmt: skip
    print_bench(result, args.json)
    return 0


def cmd_bench_generate(args: argparse.Namespace) -> int:
    from m2l_l2m.cli.bench import bench_generate, print_generate_bench

    result = bench_generate(batch=args.batch, beam=args.beam, samples=args.samples, steps=args.steps,
                            reference_items=args.reference_items, threads=args.threads)  # fmt: skip
    print_generate_bench(result, args.json)
    return 0


def cmd_generate(args: argparse.Namespace) -> int:
    import torch

    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.cli.evaluate import read_checkpoint_info
    from m2l_l2m.data.mmm import write_mmm
    from m2l_l2m.data.text import tokenize
    from m2l_l2m.decoding.generate import to_mmm, to_radians
    from m2l_l2m.lit.l2m_module import L2MModule

    ckpt = resolve_checkpoint_path(args.ckpt)
    tokens = tokenize(args.sentence)
    if not tokens:
        raise ValueError(f"the sentence {args.sentence!r} has no words after normalisation")
    task = read_checkpoint_info(ckpt).get("task")
    if task != "l2m":
        raise ValueError(f"{ckpt} is a {task!r} checkpoint; generating motions needs a language-to-motion ('l2m') one")
    module = L2MModule.load_from_checkpoint(ckpt, map_location="cpu", roundtrip_m2l_ckpt=None).eval()
    unknown = module.vocab.unknown(tokens)
    if unknown:
        print(f"m2l: warning: not in the vocabulary, encoded as UNK: {', '.join(unknown)}", file=sys.stderr)
    ids = torch.tensor([module.vocab.encode(tokens)])
    result = module.generate(ids, torch.tensor([ids.shape[1]]), width=args.width, seed=args.seed,
                             max_length=args.max_length)  # fmt: skip
    out = Path(args.out or f"outputs/generated/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    out.mkdir(parents=True, exist_ok=True)
    joints = module.hparams.data_state["joints"]
    for k in range(result.frames.shape[1]):
        length = int(result.lengths[0, k])
        angles = to_radians(result.frames[0, k], max(length, 1), module.norm)
        path = out / f"rank{k + 1}_mmm.xml"
        write_mmm(to_mmm(angles, joints), path)
        print(f"{k + 1}. log p = {float(result.scores[0, k]):.1f}, {length / 10:.1f} s -> {path}")
    return 0


def cmd_analyze_tsne(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.tsne import tsne_pictures
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.cli.evaluate import datamodule_for, read_checkpoint_info

    options = {"split": "test", "out": None, "seed": "0", "ckpt_path": None, "wandb": "false"}
    for item in args.options:
        key, sep, value = item.partition("=")
        if not sep or key not in options:
            raise ValueError(f"expected key=value with key in {', '.join(options)}, got {item!r}")
        options[key] = value
    if not options["ckpt_path"]:
        raise ValueError("m2l analyze tsne needs ckpt_path=<checkpoint or run folder>")
    ckpt = resolve_checkpoint_path(options["ckpt_path"])
    task = read_checkpoint_info(ckpt).get("task")
    if task == "m2l":
        from m2l_l2m.lit.m2l_module import M2LModule

        module = M2LModule.load_from_checkpoint(ckpt, map_location="cpu")
    else:
        from m2l_l2m.lit.l2m_module import L2MModule

        module = L2MModule.load_from_checkpoint(ckpt, map_location="cpu", roundtrip_m2l_ckpt=None)
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    out = Path(options["out"] or f"outputs/analysis/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    paths = tsne_pictures(module, dm, options["split"], out, seed=int(options["seed"]))
    for path in paths:
        print(f"wrote {path}")
    if options["wandb"].lower() in ("1", "true", "yes"):
        print(f"logged to the wandb run in {log_pictures_to_wandb(paths, out, {'ckpt_path': str(ckpt), **options})}")
    return 0


def log_pictures_to_wandb(paths: Sequence[Path], out: Path, config: dict) -> Path:
    """Log PNG files as one offline wandb run (unless WANDB_MODE says otherwise) under ``out``;
    upload later with ``wandb sync``. Returns the run's folder."""
    import wandb

    run = wandb.init(project="m2l_l2m", dir=str(out), job_type="analysis", config=config,
                     mode=os.environ.get("WANDB_MODE", "offline"))  # fmt: skip
    try:
        run.log({"analysis/tsne": [wandb.Image(str(p), caption=p.stem) for p in paths]})
        return Path(run.dir).parent
    finally:
        run.finish()


def cmd_analyze_generation(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.generation import diagnose, diagnosis_markdown, plot_diagnosis
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.cli.evaluate import datamodule_for, read_checkpoint_info
    from m2l_l2m.cli.hydra_app import write_json
    from m2l_l2m.lit.l2m_module import L2MModule

    ckpt = resolve_checkpoint_path(args.ckpt)
    task = read_checkpoint_info(ckpt).get("task")
    if task != "l2m":
        raise ValueError(f"{ckpt} is a {task!r} checkpoint; the generation diagnostics need a language-to-motion one")
    module = L2MModule.load_from_checkpoint(ckpt, map_location="cpu", roundtrip_m2l_ckpt=None).eval()
    if args.width is not None:
        module.generation["width"] = args.width
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    out = Path(args.out or f"outputs/analysis/generation/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    bar = _progress(f"diagnosing {args.split}")
    task = bar.add_task("sentences", total=args.max_sentences)
    with bar:
        result = diagnose(module, dm, args.split, args.max_sentences, progress=lambda n: bar.update(task, completed=n))
    paths = plot_diagnosis(result, out, module.hparams.data_state["joints"])
    result.pop("_examples")
    result["checkpoint"] = str(ckpt)
    markdown = diagnosis_markdown(result, title=str(ckpt))
    write_json(out / "diagnosis.json", result)
    (out / "diagnosis.md").write_text(markdown)
    print(markdown)
    print(f"wrote {out / 'diagnosis.json'}, {out / 'diagnosis.md'} and {len(paths)} pictures in {out}")
    return 0


def cmd_analyze_curves(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.curves import CURVES_FILE, plot_curves, read_history

    run = Path(args.run_dir)
    path = plot_curves(read_history(run), Path(args.out) if args.out else run / CURVES_FILE, title=run.name)
    print(f"wrote {path}")
    return 0


def cmd_sweep_summary(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.sweep import summarize

    result = summarize(args.sweep_dir, metric=args.metric, out_dir=args.out)
    print(result["markdown"])
    for path in result["files"]:
        print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="m2l", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    data = commands.add_parser("data", help="inspect and generate corpora").add_subparsers(
        dest="data_command", required=True
    )
    stats = data.add_parser("stats", help="corpus statistics before and after the paper's filter")
    stats.add_argument("path", help="a KIT-ML release: folder or zip")
    stats.add_argument("--json", action="store_true", help='print {"before": ..., "after": ..., "skipped": ...}')
    stats.add_argument("--on-error", choices=("raise", "skip"), default="raise", help="on a bad record")
    stats.add_argument("--max-duration", type=float, default=30.0, help="seconds; longer motions are dropped")
    stats.add_argument("--min-annotations", type=int, default=1)
    stats.set_defaults(func=cmd_data_stats)

    from m2l_l2m.data.synthetic.release import PRESETS

    prepare = data.add_parser("prepare", help="read, filter, split and normalise a corpus into the cache; timed")
    prepare.add_argument("path", nargs="?", help="a KIT-ML release (default: the synthetic --preset)")
    prepare.add_argument("--preset", default="small", help="synthetic preset when no PATH is given")
    prepare.add_argument("--seed", type=int, default=0)
    prepare.add_argument("--data-root", default="outputs/data")
    prepare.add_argument("--cache-dir", default="outputs/cache")
    prepare.add_argument("--split-ids", default=None, help="folder of published train/val/test ID lists")
    prepare.add_argument("--on-error", choices=("raise", "skip"), default="raise")
    prepare.set_defaults(func=cmd_data_prepare)

    synth = data.add_parser("synth", help="write the synthetic corpus in the KIT-ML layout")
    synth.add_argument("--preset", default="small", help=f"one of {', '.join(PRESETS)} (default small)")
    synth.add_argument("--seed", type=int, default=0)
    synth.add_argument("--out", required=True, help="folder to write (with --zip: the zip file)")
    synth.add_argument("--zip", action="store_true", help="write one zip instead of a folder")
    synth.add_argument("--force", action="store_true", help="overwrite a non-empty OUT")
    synth.add_argument("--workers", type=int, default=1, help="processes generating motions")
    synth.add_argument("--plot", action="store_true", help="also draw one PNG of joint trajectories per kind")
    synth.add_argument("--plot-dir", default="outputs/plots/synthetic", help="where --plot writes")
    synth.set_defaults(func=cmd_data_synth)

    gen = commands.add_parser("generate", help="ranked motions (MMM XML, 100 Hz) for a sentence")
    gen.add_argument("ckpt", help="a language-to-motion checkpoint, or its run folder")
    gen.add_argument("sentence")
    gen.add_argument("--out", default=None, help="folder for rank<k>_mmm.xml (default outputs/generated/<time>)")
    gen.add_argument("--width", type=int, default=None, help="beam width (default: the checkpoint's)")
    gen.add_argument("--max-length", type=int, default=None, help="steps at 10 Hz (default: the checkpoint's)")
    gen.add_argument("--seed", type=int, default=0)
    gen.set_defaults(func=cmd_generate)

    analyze = commands.add_parser("analyze", help="analysis pictures").add_subparsers(
        dest="analyze_command", required=True
    )
    tsne = analyze.add_parser("tsne", help="t-SNE of context vectors: by kind, and walking motions by direction")
    tsne.add_argument("options", nargs="*", help="ckpt_path=... [split=test] [out=DIR] [seed=0] [wandb=false]")
    tsne.set_defaults(func=cmd_analyze_tsne)
    generation = analyze.add_parser(
        "generation", help="why generated motions do (not) follow the sentence: tables (MD, JSON) and pictures"
    )
    generation.add_argument("ckpt", help="a language-to-motion checkpoint, or its run folder")
    generation.add_argument("--split", default="test", choices=["train", "val", "test"])
    generation.add_argument("--max-sentences", type=int, default=128, help="sentences of the split (default 128)")
    generation.add_argument("--width", type=int, default=None, help="beam width (default: the checkpoint's)")
    generation.add_argument("--out", default=None, help="folder (default outputs/analysis/generation/<time>)")
    generation.set_defaults(func=cmd_analyze_generation)
    curves = analyze.add_parser("curves", help="training curves (loss, BLEU per rank) of a run folder, as PNG")
    curves.add_argument("run_dir", help="an m2l-train run folder (with history.json)")
    curves.add_argument("--out", default=None, help="PNG file (default <run_dir>/curves.png)")
    curves.set_defaults(func=cmd_analyze_curves)

    sweep = commands.add_parser("sweep", help="Hydra multiruns").add_subparsers(dest="sweep_command", required=True)
    summary = sweep.add_parser("summary", help="table of each job's overrides and metrics (MD, CSV), PNG per parameter")
    summary.add_argument("sweep_dir", help="a multirun folder (outputs/train/<task>/multiruns/<time>)")
    summary.add_argument("--metric", default=None, help="sort and plot by this metric (default: the optimised one)")
    summary.add_argument("--out", default=None, help="where to write (default: the sweep folder)")
    summary.set_defaults(func=cmd_sweep_summary)

    bench = commands.add_parser("bench", help="benchmarks that print figures").add_subparsers(
        dest="bench_command", required=True
    )
    decode = bench.add_parser("decode", help="batched beam decoding vs the per-example implementation")
    decode.add_argument("--json", action="store_true")
    decode.add_argument("--batch", type=int, default=128)
    decode.add_argument("--beam", type=int, default=5)
    decode.add_argument("--steps", type=int, default=70, help="motion length at 10 Hz")
    decode.add_argument("--max-length", type=int, default=30, help="words per description")
    decode.add_argument("--reference-items", type=int, default=8, help="motions for the per-example run")
    decode.add_argument("--threads", type=int, default=None)
    decode.set_defaults(func=cmd_bench_decode)
    generate = bench.add_parser("generate", help="batched sampling beam generation vs per-example; LN-GRU step")
    generate.add_argument("--json", action="store_true")
    generate.add_argument("--batch", type=int, default=16)
    generate.add_argument("--beam", type=int, default=5)
    generate.add_argument("--samples", type=int, default=10)
    generate.add_argument("--steps", type=int, default=70, help="motion length at 10 Hz")
    generate.add_argument("--reference-items", type=int, default=2)
    generate.add_argument("--threads", type=int, default=None)
    generate.set_defaults(func=cmd_bench_generate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (DataFormatError, FileNotFoundError, FileExistsError, ValueError) as err:
        print(f"m2l: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
