"""``m2l analyze tsne|generation|oracle-gap|context-probe|attention|curves``: pictures and tables about trained
models and runs."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence
from pathlib import Path

from m2l_l2m.cli.console import progress, warn
from m2l_l2m.errors import UsageError

_TSNE_LEGACY_KEYS = {"ckpt_path": "ckpt", "split": "split", "out": "out", "seed": "seed", "wandb": "wandb"}


def _tsne_arguments(args: argparse.Namespace) -> argparse.Namespace:
    """Fold the deprecated ``key=value`` spelling (``ckpt_path=... split=test``) into the flags."""
    legacy = [t for t in args.ckpt if "=" in t]
    plain = [t for t in args.ckpt if "=" not in t]
    if legacy:
        warn("`m2l analyze tsne key=value ...` is deprecated and goes in the next release; "
             "write `m2l analyze tsne CKPT [--split S] [--out DIR] [--seed N] [--wandb]`")  # fmt: skip
    for item in legacy:
        key, _, value = item.partition("=")
        if key not in _TSNE_LEGACY_KEYS:
            raise UsageError(f"expected key=value with key in {', '.join(_TSNE_LEGACY_KEYS)}, got {item!r}")
        if key == "ckpt_path":
            plain.append(value)
        elif key == "wandb":
            args.wandb = value.lower() in ("1", "true", "yes")
        else:
            setattr(args, key, int(value) if key == "seed" else value)
    if len(plain) != 1:
        raise UsageError("m2l analyze tsne needs one checkpoint or run folder")
    args.ckpt = plain[0]
    return args


def cmd_analyze_tsne(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.tsne import tsne_pictures
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.lit.loading import load_module

    args = _tsne_arguments(args)
    ckpt = resolve_checkpoint_path(args.ckpt)
    module = load_module(ckpt)
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    out = Path(args.out or f"outputs/analysis/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    paths = tsne_pictures(module, dm, args.split, out, seed=args.seed)
    for path in paths:
        print(f"wrote {path}")
    if args.wandb:
        config = {"ckpt_path": str(ckpt), "split": args.split, "seed": args.seed, "out": str(out)}
        print(f"logged to the wandb run in {log_pictures_to_wandb(paths, out, config)}")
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
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.jsonfile import write_json
    from m2l_l2m.lit.loading import load_module

    ckpt = resolve_checkpoint_path(args.ckpt)
    module = load_module(ckpt, "l2m")
    module.configure_generation(width=args.width)
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    out = Path(args.out or f"outputs/analysis/generation/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    bar = progress(f"diagnosing {args.split}")
    task = bar.add_task("sentences", total=args.max_sentences)
    with bar:
        result = diagnose(module, dm, args.split, args.max_sentences, progress=lambda n: bar.update(task, completed=n))
    paths = plot_diagnosis(result, out, module.layout.names)
    result.pop("_examples")
    result["checkpoint"] = str(ckpt)
    markdown = diagnosis_markdown(result, title=str(ckpt))
    write_json(out / "diagnosis.json", result)
    (out / "diagnosis.md").write_text(markdown)
    print(markdown)
    print(f"wrote {out / 'diagnosis.json'}, {out / 'diagnosis.md'} and {len(paths)} pictures in {out}")
    return 0


def _synthetic_checkpoint(path: str, command: str):  # noqa: ANN202
    """(checkpoint path, module, set-up DataModule of its corpus, truths of the given motion IDs)."""
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.lit.loading import load_module

    ckpt = resolve_checkpoint_path(path)
    module = load_module(ckpt)
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    where = {m: i for i, m in enumerate(dm.corpus.motion_ids)}

    def truths_of(motion_ids: Sequence[str]) -> list[dict]:
        truths = [dm.corpus.meta[where[m]].get("synthetic") for m in motion_ids]
        if not truths or any(t is None for t in truths):
            raise UsageError(f"{ckpt}: m2l analyze {command} needs the synthetic corpus (its motions' true sides "
                             "and directions)")  # fmt: skip
        return truths

    return ckpt, module, dm, truths_of


def _write_table(out: Path, stem: str, payload: dict, markdown: str) -> None:
    from m2l_l2m.jsonfile import write_json

    write_json(out / f"{stem}.json", payload)
    (out / f"{stem}.md").write_text(markdown)
    print(markdown)
    print(f"wrote {out / (stem + '.json')} and {out / (stem + '.md')}")


def cmd_analyze_oracle_gap(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.oracle_gap import oracle_gap_markdown, oracle_gaps
    from m2l_l2m.data.motion import downsample

    ckpt, module, dm, truths_of = _synthetic_checkpoint(args.ckpt, "oracle-gap")
    indices = dm.corpus.splits[args.split]
    truths = truths_of([dm.corpus.motion_ids[i] for i in indices])
    motions = [downsample(dm.corpus.joints[i], dm.factor, dm.eval_offset).numpy() for i in indices]
    gaps = oracle_gaps(motions, truths, module.layout.names, bins=args.bins, min_motions=args.min_motions)
    out = Path(args.out or f"outputs/analysis/oracle_gap/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    markdown = oracle_gap_markdown(gaps, title=f"{ckpt} ({args.split}, {len(motions)} motions, {args.bins} bins)")
    _write_table(out, "oracle_gap", {"checkpoint": str(ckpt), "split": args.split, "bins": args.bins, "gaps": gaps},
                 markdown)  # fmt: skip
    return 0


def cmd_analyze_context_probe(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.context_probe import probe_markdown, probe_words
    from m2l_l2m.analysis.tsne import context_vectors

    ckpt, module, dm, truths_of = _synthetic_checkpoint(args.ckpt, "context-probe")

    def split_data(split: str):  # noqa: ANN202
        vectors, ids = context_vectors(module, dm, split)
        return vectors, truths_of(ids)

    probes = probe_words(split_data("train"), split_data(args.split), min_examples=args.min_examples)
    out = Path(args.out or f"outputs/analysis/context_probe/{time.strftime('%Y-%m-%d_%H-%M-%S')}")
    markdown = probe_markdown(probes, title=f"{ckpt} ({module.task}, fitted on train, held out: {args.split})")
    _write_table(out, "context_probe", {"checkpoint": str(ckpt), "task": module.task, "held_out": args.split,
                                        "probes": probes}, markdown)  # fmt: skip
    return 0


def cmd_analyze_curves(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.curves import CURVES_FILE, plot_curves, read_history

    run = Path(args.run_dir)
    path = plot_curves(read_history(run), Path(args.out) if args.out else run / CURVES_FILE, title=run.name)
    print(f"wrote {path}")
    return 0


def cmd_analyze_attention(args: argparse.Namespace) -> int:
    import re

    import torch

    from m2l_l2m.analysis.attention import attention_map, plot_attention
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.data.inputs import checkpoint_downsampling
    from m2l_l2m.data.motion import downsample, pad_motions
    from m2l_l2m.lit.loading import load_module

    ckpt = resolve_checkpoint_path(args.ckpt)
    module = load_module(ckpt, "m2l")
    if module.model.decoder.attention is None:
        raise UsageError(f"{ckpt} was trained without attention (model.net.attention=false): nothing to draw")
    state = module.hparams.data_state
    config = state["data_config"]
    factor, offset = checkpoint_downsampling(config)
    if re.fullmatch(r"\d{5}", args.input) and not Path(args.input).exists():
        from m2l_l2m.evaluation.common import datamodule_for

        corpus = datamodule_for(config, {}, 64).corpus
        if args.input not in corpus.motion_ids:
            raise UsageError(f"motion {args.input} is not in the corpus of {ckpt} ({len(corpus.motion_ids)} motions)")
        name = args.input
        features = downsample(corpus.joints[corpus.motion_ids.index(args.input)], factor, offset)
    else:
        from m2l_l2m.data.inputs import checkpoint_model_input, iter_motion_inputs

        items = list(iter_motion_inputs(args.input, ids=[args.id] if args.id else None))
        if len(items) != 1:
            raise UsageError(f"{args.input} holds {len(items)} motions: pick one with --id")
        name = items[0].id
        features = torch.from_numpy(checkpoint_model_input(items[0], state, module.norm))
    motion, _ = pad_motions([torch.as_tensor(features)])
    result = attention_map(module, motion[0])
    out = Path(args.out or f"outputs/analysis/attention/attention_{name}.png")
    plot_attention(result, out, title=f'motion {name}: "{result["description"]}" (log p {result["log_prob"]:.2f})')
    print(f'{name}: "{result["description"]}" (log p {result["log_prob"]:.2f}); wrote {out}')
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.compare import comparison_markdown, load_results

    names = args.names or [Path(f).parent.name if Path(f).name == "eval" else Path(f).name for f in args.folders]
    _check_names(names, args.folders)
    return _print_table(comparison_markdown([(n, load_results(f)) for n, f in zip(names, args.folders)], args.split),
                        args.out)  # fmt: skip


def cmd_seeds(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.seeds import load_run, seeds_markdown

    names = args.names or [Path(f).name for f in args.folders]
    _check_names(names, args.folders)
    return _print_table(seeds_markdown([(n, load_run(f)) for n, f in zip(names, args.folders)]), args.out)


def _check_names(names: list[str], folders: list[str]) -> None:
    if len(names) != len(folders):
        raise UsageError(f"--names gives {len(names)} names for {len(folders)} folders")


def _print_table(table: str, out: str | None) -> int:
    """Print a markdown table, and write it to ``out`` too where given."""
    print(table, end="")
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(table)
    return 0


def add_seeds_command(commands: argparse._SubParsersAction) -> None:
    """Add ``seeds`` (figures of several make-train runs, mean and range) to the ``m2l`` parser."""
    seeds = commands.add_parser(
        "seeds", help="one table of several seeds' figures (mean, range, each seed) from make-train folders",
    )  # fmt: skip
    seeds.add_argument("folders", nargs="+", help="make-train run folders (their <stage>/eval/results.json)")
    seeds.add_argument("--names", nargs="+", default=None, help="column names (default: the folders' names)")
    seeds.add_argument("--out", default=None, help="also write the table to this markdown file")
    seeds.set_defaults(func=cmd_seeds)


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add the ``analyze``, ``compare`` and ``seeds`` commands to the ``m2l`` parser."""
    add_seeds_command(commands)
    compare = commands.add_parser(
        "compare", help="language-to-motion models side by side, from their m2l-eval folders",
        description="One table of the round trip, the judge, speed, durations, counts and the ranks' spread.",
        epilog="example: m2l compare outputs/make_train/<run>/l2m/eval outputs/make_train/<run>/l2m_tokens/eval",
    )  # fmt: skip
    compare.add_argument("folders", nargs="+", help="m2l-eval output folders of language-to-motion checkpoints")
    compare.add_argument("--names", nargs="+", default=None, help="column names (default: the run folders' names)")
    compare.add_argument("--split", default="test", help="the split to show (default test)")
    compare.add_argument("--out", default=None, help="also write the table to this markdown file")
    compare.set_defaults(func=cmd_compare)
    analyze = commands.add_parser("analyze", help="analysis pictures").add_subparsers(
        dest="analyze_command", required=True
    )
    tsne = analyze.add_parser("tsne", help="t-SNE of context vectors: by kind, and walking motions by direction")
    tsne.add_argument("ckpt", nargs="+", metavar="CKPT", help="a checkpoint or run folder of either direction")
    tsne.add_argument("--split", default="test", choices=["train", "val", "test"])
    tsne.add_argument("--out", default=None, help="folder (default outputs/analysis/<time>)")
    tsne.add_argument("--seed", type=int, default=0)
    tsne.add_argument("--wandb", action="store_true", help="also log the pictures as an offline wandb run")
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
    oracle = analyze.add_parser(
        "oracle-gap", help="what a side or direction word could tell about the motion, nats per frame (synthetic)"
    )
    oracle.add_argument("ckpt", help="a checkpoint or run folder of either direction: its corpus and features")
    oracle.add_argument("--split", default="train", choices=["train", "val", "test"])
    oracle.add_argument("--bins", type=int, default=10, help="bins of progress t / T (default 10)")
    oracle.add_argument("--min-motions", type=int, default=3, help="motions per word at least (default 3)")
    oracle.add_argument("--out", default=None, help="folder (default outputs/analysis/oracle_gap/<time>)")
    oracle.set_defaults(func=cmd_analyze_oracle_gap)
    probe = analyze.add_parser(
        "context-probe", help="can a side or direction be read linearly from the context vectors? (synthetic)"
    )
    probe.add_argument("ckpt", help="a checkpoint or run folder of either direction")
    probe.add_argument("--split", default="test", choices=["val", "test"], help="held-out split (default test)")
    probe.add_argument("--min-examples", type=int, default=4, help="examples per word and split at least (default 4)")
    probe.add_argument("--out", default=None, help="folder (default outputs/analysis/context_probe/<time>)")
    probe.set_defaults(func=cmd_analyze_context_probe)
    attention = analyze.add_parser("attention", help="attention weights of an m2l model: words x motion steps (PNG)")
    attention.add_argument("ckpt", help="a motion-to-language checkpoint trained with model.net.attention=true")
    attention.add_argument("input", help="a motion ID of the checkpoint's corpus, an MMM file, or a release (--id)")
    attention.add_argument("--id", default=None, help="the motion of a release")
    attention.add_argument("--out", default=None, help="PNG (default outputs/analysis/attention/attention_<id>.png)")
    attention.set_defaults(func=cmd_analyze_attention)
    curves = analyze.add_parser("curves", help="training curves (loss, BLEU per rank) of a run folder, as PNG")
    curves.add_argument("run_dir", help="an m2l-train run folder (with history.json)")
    curves.add_argument("--out", default=None, help="PNG file (default <run_dir>/curves.png)")
    curves.set_defaults(func=cmd_analyze_curves)
