"""``m2l data stats|synth|prepare``: inspect, generate and prepare corpora."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from m2l_l2m.cli.console import console, interactive, progress
from m2l_l2m.data.errors import DataFormatError


@contextmanager
def _records_bar(label: str, shown: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A progress bar of records while the block runs (None where it is not shown): the callback
    ``(done, total)`` the readers take."""
    if not shown:
        yield None
        return
    bar = progress(label)
    task = bar.add_task("records", total=None)
    bar.start()
    try:
        yield lambda done, total: bar.update(task, completed=done, total=total)
    finally:
        bar.stop()


def _not_a_release(path: Path) -> DataFormatError:
    """The error for a path that holds no motion: what was expected."""
    expected = ("expected a KIT-ML release (NNNNN_mmm.xml motions with NNNNN_annotations.json, in a folder or a zip) "
                "or a folder in the HumanML3D layout (new_joint_vecs/<id>.npy with texts/<id>.txt)")  # fmt: skip
    return DataFormatError(str(path), "", f"no motion record; {expected}")


def _read_summaries(path: str, on_error: str, skipped: list, callback) -> tuple[list, str]:  # noqa: ANN001
    """Every motion's summary in either layout, and the layout's name."""
    from m2l_l2m.data.humanml3d import feature_width, frame_rate_of, is_humanml3d, iter_humanml3d
    from m2l_l2m.data.kitml import iter_release
    from m2l_l2m.data.stats import MotionSummary

    if is_humanml3d(path):
        rate = frame_rate_of(feature_width(path))
        records = iter_humanml3d(path, on_error=on_error, skipped=skipped, progress=callback)
        summaries = [MotionSummary.of(r.id, r.features.shape[0] / rate, r.annotations) for r in records]
        return summaries, f"HumanML3D layout, {rate:g} Hz"
    records = iter_release(path, on_error=on_error, skipped=skipped, progress=callback)
    return [MotionSummary.of(r.id, r.motion.duration, r.annotations) for r in records], "KIT-ML release"


def cmd_data_stats(args: argparse.Namespace) -> int:
    from m2l_l2m.data.kitml import SkippedRecord
    from m2l_l2m.data.stats import STAT_KEYS, before_after

    skipped: list[SkippedRecord] = []
    with _records_bar(f"reading {Path(args.path).name}", not args.json and interactive()) as callback:
        summaries, layout = _read_summaries(args.path, args.on_error, skipped, callback)
    if not summaries and not skipped:
        raise _not_a_release(Path(args.path))
    result = before_after(summaries, args.max_duration, args.min_annotations)
    result["layout"] = layout
    result["skipped"] = [{"id": s.id, "file": s.file, "reason": s.reason} for s in skipped]
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    from rich.table import Table

    table = Table(title=f"{args.path} ({layout})", caption=f"filter: duration < {args.max_duration:g} s, "
                  f">= {args.min_annotations} annotation(s); words and vocabulary after normalisation")  # fmt: skip
    table.add_column("")
    for key in STAT_KEYS:
        table.add_column(key, justify="right")
    for when in ("before", "after"):
        table.add_row(when, *[f"{result[when][k]:,}" for k in STAT_KEYS])
    terminal = console()
    terminal.print(table)
    if skipped:
        terminal.print(f"[yellow]skipped {len(skipped)} record(s):[/yellow]")
        for s in skipped:
            terminal.print(f"  {s.id}: {s.reason}", markup=False, highlight=False)
    return 0


def cmd_data_export_humanml3d(args: argparse.Namespace) -> int:
    from m2l_l2m.data.humanml3d_export import export_humanml3d
    from m2l_l2m.data.synthetic.release import ensure_release

    release = args.release or str(ensure_release(args.preset, args.seed, args.data_root))
    started = time.perf_counter()
    with _records_bar(f"export {Path(release).name}", interactive()) as callback:
        summary = export_humanml3d(release, args.out, on_error=args.on_error, split_seed=args.split_seed,
                                   force=args.force, progress=callback, units=args.units)  # fmt: skip
    sizes = " / ".join(f"{name} {n}" for name, n in summary.splits.items())
    seconds = time.perf_counter() - started
    print(f"wrote {summary.motions} motions ({sizes}) in {args.units} units to {summary.out} in {seconds:.1f} s; "
          f"{summary.without_captions} "
          f"without annotation and {len(summary.skipped)} bad record(s) passed over")  # fmt: skip
    for s in summary.skipped:
        print(f"  {s.id}: {s.reason}")
    return 0


def cmd_data_synth(args: argparse.Namespace) -> int:
    from m2l_l2m.data.synthetic.release import check_arguments, generate_release

    check_arguments(args.preset, args.seed)
    started = time.perf_counter()
    with _records_bar(f"synth {args.preset}", interactive()) as callback:
        out = generate_release(args.preset, args.seed, args.out, as_zip=args.zip, force=args.force,
                               workers=args.workers, progress=callback)  # fmt: skip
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
    corpus = prepare_corpus(config, args.cache_dir, progress=interactive())
    seconds = time.perf_counter() - started
    sizes = " / ".join(f"{name} {len(ids)}" for name, ids in corpus.splits.items())
    print(f"{path}: {len(corpus.motion_ids)} motions ({sizes}), vocabulary {len(corpus.vocab)}, "
          f"{len(corpus.skipped)} skipped; {seconds:.2f} s")  # fmt: skip
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add the ``data`` group to the ``m2l`` parser."""
    data = commands.add_parser("data", help="inspect and generate corpora").add_subparsers(
        dest="data_command", required=True
    )
    stats = data.add_parser("stats", help="corpus statistics before and after the paper's filter")
    stats.add_argument("path", help="a KIT-ML release (folder or zip) or a folder in the HumanML3D layout")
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

    export = data.add_parser(
        "export-humanml3d",
        help="write a KIT-ML release (or the synthetic corpus) in the HumanML3D layout (Guo et al.'s 251 features)",
        description="Forward kinematics to KIT-ML's 21 joints at 12.5 Hz, Guo et al.'s feature vectors, captions, "
        "split lists and Mean/Std. Example: m2l data export-humanml3d /data/2016-10-10.zip --out /data/kit-h3d",
    )
    export.add_argument("release", nargs="?", help="a KIT-ML release (default: the synthetic --preset)")
    export.add_argument("--out", required=True, help="the folder to write")
    export.add_argument("--preset", default="small", help="synthetic preset when no RELEASE is given")
    export.add_argument("--seed", type=int, default=0, help="synthetic corpus seed")
    export.add_argument("--data-root", default="outputs/data")
    export.add_argument("--split-seed", type=int, default=0, help="seed of the train/val/test split")
    export.add_argument("--on-error", choices=("raise", "skip"), default="raise")
    export.add_argument("--force", action="store_true", help="overwrite a non-empty OUT")
    export.add_argument("--units", choices=("kit", "physical"), default="kit",
                        help="kit (default): the published KIT-ML files' units, millimetres of the 1 m MMM reference "
                        "body, Guo et al.'s contact threshold; physical: millimetres of a 1.75 m body, contacts "
                        "below 0.894 m/s (docs/data.md)")  # fmt: skip
    export.set_defaults(func=cmd_data_export_humanml3d)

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
