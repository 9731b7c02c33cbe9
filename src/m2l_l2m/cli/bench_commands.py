"""``m2l bench decode|generate``: benchmarks that print figures (the timing code is in :mod:`m2l_l2m.cli.bench`)."""

from __future__ import annotations

import argparse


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


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add the ``bench`` group to the ``m2l`` parser."""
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
