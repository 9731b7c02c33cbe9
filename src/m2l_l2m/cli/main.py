"""The plain ``m2l`` command: corpora (``data stats|synth|prepare``), the trained models on your own
input (``generate``, ``describe``), pictures (``render``, ``analyze tsne|curves|generation``),
``sweep summary``, benchmarks (``bench decode|generate|train``) and the interactive page (``demo``).

Each command group lives in its own module (``cli/*_commands.py``); this one only assembles them."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from m2l_l2m.cli import (
    analysis_commands,
    bench_commands,
    data_commands,
    demo_commands,
    inference_commands,
    protocol_commands,
    sweep_commands,
)
from m2l_l2m.cli.examples import add_examples
from m2l_l2m.errors import M2LError

DESCRIPTION = """Motion and language: corpora, trained models on your own input, pictures, sweeps,
benchmarks and the demo page. Training and evaluation are m2l-train and m2l-eval."""

EXAMPLES = """examples:
  m2l data stats /data/2016-10-10.zip                       the corpus before and after the paper's filter
  m2l generate outputs/make_train/<run>/l2m "a person walks forward" --out walk/
  m2l describe outputs/make_train/<run>/m2l_root motion_mmm.xml
  m2l render motion_mmm.xml --strip 8 --out strip.png
  m2l protocol gen/ --real /data/KIT-ML --evaluator finest.tar --word-vectors glove/   the papers' table for a folder
  m2l demo                                                  the newest make-train models in a browser page
  m2l demo --host 0.0.0.0 --max-workdir-mb 300              the page for others: bounded disk, a line of visitors
  m2l bench demo --clients 4 --calls 12                     the page under load: memory, disk, stop time

m2l COMMAND --help tells more about each command."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="m2l", description=DESCRIPTION, epilog=EXAMPLES,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    commands = parser.add_subparsers(dest="command", required=True)
    groups = (data_commands, inference_commands, analysis_commands, protocol_commands, sweep_commands, bench_commands,
              demo_commands)  # fmt: skip
    for group in groups:
        group.add_commands(commands)
    add_examples(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (M2LError, FileNotFoundError, FileExistsError) as err:
        # what the user gave (a file, a checkpoint, a setting) in one line; anything else is a bug
        # or the machine (a shape, out of memory) and shows its traceback
        print(f"m2l: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
