"""``m2l sweep summary``: tables and pictures of a Hydra multirun."""

from __future__ import annotations

import argparse


def cmd_sweep_summary(args: argparse.Namespace) -> int:
    from m2l_l2m.analysis.sweep import summarize

    result = summarize(args.sweep_dir, metric=args.metric, out_dir=args.out)
    print(result["markdown"])
    for path in result["files"]:
        print(f"wrote {path}")
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` group to the ``m2l`` parser."""
    sweep = commands.add_parser("sweep", help="Hydra multiruns").add_subparsers(dest="sweep_command", required=True)
    summary = sweep.add_parser("summary", help="table of each job's overrides and metrics (MD, CSV), PNG per parameter")
    summary.add_argument("sweep_dir", help="a multirun folder (outputs/train/<task>/multiruns/<time>)")
    summary.add_argument("--metric", default=None, help="sort and plot by this metric (default: the optimised one)")
    summary.add_argument("--out", default=None, help="where to write (default: the sweep folder)")
    summary.set_defaults(func=cmd_sweep_summary)
