"""``m2l bench decode|generate|speed|train|demo``: benchmarks that print figures (the timing code is in
:mod:`m2l_l2m.perf`: ``decode_bench``, ``generate_bench``, ``generation_speed``, ``train_bench``,
``demo_load``)."""

from __future__ import annotations

import argparse
import json


def cmd_bench_decode(args: argparse.Namespace) -> int:
    from m2l_l2m.perf.decode_bench import bench_decode, print_decode_bench

    result = bench_decode(
        batch=args.batch, beam=args.beam, steps=args.steps, max_length=args.max_length,
        single_items=args.single_items, threads=args.threads, repeats=args.repeats, ckpt=args.ckpt,
        motions=args.motions, limit=args.limit, workers=args.workers,
    )  # fmt: skip
    print_decode_bench(result, args.json)
    return 0


def cmd_bench_generate(args: argparse.Namespace) -> int:
    from m2l_l2m.perf.generate_bench import bench_generate, print_generate_bench

    result = bench_generate(batch=args.batch, beam=args.beam, samples=args.samples, steps=args.steps,
                            single_items=args.single_items, threads=args.threads,
                            compile_cells=args.compile, ckpt=args.ckpt)  # fmt: skip
    print_generate_bench(result, args.json)
    return 0


def cmd_bench_speed(args: argparse.Namespace) -> int:
    from m2l_l2m.perf.generation_speed import generation_speed

    for run in args.runs:
        r = generation_speed(run, args.sentences, args.repeats)
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{r['model']}: {r['seconds']:.2f} s for {r['sentences']} sentences x {r['width']} motions = "
                  f"{r['motions_per_s']:.1f} motions/s (best of {args.repeats})")  # fmt: skip
    return 0


def cmd_bench_train(args: argparse.Namespace) -> int:
    from m2l_l2m.perf.train_bench import bench_train, print_train_bench

    result = bench_train(task=args.task, batch=args.batch, batches=args.batches, compile_cells=args.compile,
                         threads=args.threads)  # fmt: skip
    if args.json:
        print(json.dumps(result))
    else:
        print_train_bench(result)
    return 0


def cmd_bench_demo(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    from m2l_l2m.perf.demo_load import load_demo, print_load_report

    page_args = [*(["--m2l", args.m2l] if args.m2l else []), *(["--l2m", *args.l2m] if args.l2m else []),
                 "--concurrency", str(args.concurrency), "--max-wait", str(args.max_wait)]  # fmt: skip
    workdir = Path(args.workdir) if args.workdir else Path(tempfile.mkdtemp(prefix="m2l-demo-load-"))
    report = load_demo(page_args, workdir, clients=args.clients, calls=args.calls, width=args.width,
                       bound_mb=args.max_workdir_mb)  # fmt: skip
    if args.json:
        print(json.dumps(report.as_dict()))
    else:
        print_load_report(report)
    return 0 if not report.failed and report.alive_after and not report.left_behind else 1


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add the ``bench`` group to the ``m2l`` parser."""
    bench = commands.add_parser(
        "bench", help="benchmarks that print figures, with FLOPs against this machine's matmul peak"
    ).add_subparsers(dest="bench_command", required=True)
    decode = bench.add_parser("decode", help="beam decoding: lean and plain batched searches, one motion at a "
                              "time, describe_many (example: m2l bench decode --batch 64)")  # fmt: skip
    decode.add_argument("--json", action="store_true")
    decode.add_argument("--batch", type=int, default=128)
    decode.add_argument("--beam", type=int, default=5)
    decode.add_argument("--steps", type=int, default=70, help="motion length at 10 Hz (random model)")
    decode.add_argument("--max-length", type=int, default=30, help="words per description")
    decode.add_argument("--single-items", type=int, default=8, help="motions decoded one at a time")
    decode.add_argument("--repeats", type=int, default=5, help="timed runs of each batched search (median)")
    decode.add_argument("--ckpt", default=None, help="a trained m2l checkpoint or run folder instead of random weights")
    decode.add_argument("--motions", default=None, help="with --ckpt: an MMM file, or a release folder or zip")
    decode.add_argument("--limit", type=int, default=512, help="with --ckpt: at most this many motions")
    decode.add_argument("--threads", type=int, default=None)
    decode.add_argument("--workers", type=int, default=None,
                        help="batches decoded side by side by describe_many (default: torch's threads)")  # fmt: skip
    decode.set_defaults(func=cmd_bench_decode)
    generate = bench.add_parser("generate", help="batched sampling beam generation vs one sentence at a time; "
                                "the likelihood product; LN-GRU step (m2l bench generate --ckpt RUN)")  # fmt: skip
    generate.add_argument("--json", action="store_true")
    generate.add_argument("--batch", type=int, default=16)
    generate.add_argument("--beam", type=int, default=5)
    generate.add_argument("--samples", type=int, default=10)
    generate.add_argument("--steps", type=int, default=70,
                          help="frames at 10 Hz (random model: every motion; --ckpt: at most)")  # fmt: skip
    generate.add_argument("--ckpt", default=None, help="a trained l2m checkpoint or run folder, not random weights")
    generate.add_argument("--single-items", type=int, default=2, help="sentences generated one at a time")
    generate.add_argument("--compile", action="store_true", help="also time the torch.compile'd LN-GRU steps")
    generate.add_argument("--threads", type=int, default=None)
    generate.set_defaults(func=cmd_bench_generate)
    _add_speed(bench)
    train = bench.add_parser("train", help="full training steps at paper size on KIT-ML-like lengths")
    train.add_argument("--task", choices=("m2l", "l2m"), default="l2m")
    train.add_argument("--json", action="store_true")
    train.add_argument("--batch", type=int, default=64)
    train.add_argument("--batches", type=int, default=4, help="timed batches per batching scheme")
    train.add_argument("--compile", action="store_true", help="l2m: the LN-GRU steps through torch.compile")
    train.add_argument("--threads", type=int, default=None)
    train.set_defaults(func=cmd_bench_train)
    demo = bench.add_parser("demo", help="the demo page under load: clients at once, its memory and work "
                            "directory, the time a SIGTERM takes to stop it (example: m2l bench demo --clients 4 "
                            "--calls 12 --max-workdir-mb 4)")  # fmt: skip
    demo.add_argument("--json", action="store_true")
    demo.add_argument("--m2l", default=None, help="as m2l demo (default: the newest make-train run's)")
    demo.add_argument("--l2m", nargs="+", default=None, help="as m2l demo (default: the newest make-train run's)")
    demo.add_argument("--clients", type=int, default=4)
    demo.add_argument("--calls", type=int, default=12, help="generations in all, shared among the clients")
    demo.add_argument("--width", type=int, default=5, help="motions per generation")
    demo.add_argument("--max-workdir-mb", type=float, default=4.0)
    demo.add_argument("--concurrency", type=int, default=1)
    demo.add_argument("--max-wait", type=float, default=600.0, help="seconds (high: a load test wants answers)")
    demo.add_argument("--workdir", default=None, help="the page's work directory (default: a temporary folder)")
    demo.set_defaults(func=cmd_bench_demo)


def _add_speed(bench: argparse._SubParsersAction) -> None:
    """``m2l bench speed``: trained generators side by side."""
    speed = bench.add_parser("speed", help="trained language-to-motion models side by side: W ranked motions for "
                             "a batch of test sentences (example: m2l bench speed RUN/l2m RUN/l2m_tokens)")  # fmt: skip
    speed.add_argument("runs", nargs="+", help="language-to-motion checkpoints or run folders")
    speed.add_argument("--json", action="store_true")
    speed.add_argument("--sentences", type=int, default=64)
    speed.add_argument("--repeats", type=int, default=3, help="timed runs (the best is reported)")
    speed.set_defaults(func=cmd_bench_speed)
