"""The plain ``m2l`` command: corpora (``data stats|synth|prepare``), the trained models on your own
input (``generate``, ``describe``), pictures (``render``, ``analyze tsne|curves|generation``),
``sweep summary``, benchmarks (``bench decode|generate|train``) and the interactive page (``demo``).

Each command group lives in its own module (``cli/*_commands.py``); this one only assembles them."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from m2l_l2m.checkpoints import CheckpointError
from m2l_l2m.cli import (
    analysis_commands,
    bench_commands,
    data_commands,
    demo_commands,
    inference_commands,
    sweep_commands,
)
from m2l_l2m.data.errors import DataFormatError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="m2l", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    for group in (data_commands, inference_commands, analysis_commands, sweep_commands, bench_commands, demo_commands):
        group.add_commands(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (DataFormatError, CheckpointError, FileNotFoundError, FileExistsError, ValueError, RuntimeError,
            ImportError) as err:  # fmt: skip
        print(f"m2l: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
