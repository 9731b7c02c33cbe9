"""``m2l protocol``: the text-to-motion protocol for a folder of generated motions."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_protocol(args: argparse.Namespace) -> int:
    import torch

    from m2l_l2m.evaluation.protocol import load_evaluator, protocol_of_folders, write_protocol
    from m2l_l2m.evaluation.reports import protocol_markdown

    evaluator = load_evaluator(args.evaluator, torch.device("cpu"), args.word_vectors)
    protocol = protocol_of_folders(args.generated, args.real, evaluator, args.evaluator, args.split, args.repeats)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_protocol(out, protocol)
    markdown = "\n".join(protocol_markdown(protocol))
    (out / "protocol.md").write_text(markdown)
    print(markdown)
    print(f"protocol: {out / 'protocol.json'} (and protocol.md)")
    from m2l_l2m.cli.console import warn

    for line in protocol.get("units_warnings", []):
        warn(line)
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``protocol`` to the ``m2l`` parser."""
    protocol = commands.add_parser(
        "protocol",
        help="R-precision, FID, MM-Dist, Diversity, MultiModality for a folder of generated motions",
        description="Both folders in the HumanML3D layout: GENERATED holds new_joint_vecs/<id>.npy (unnormalised "
        "features) and texts/<id>.txt (the sentence each was generated from; several files with one sentence "
        "give MultiModality), REAL the recorded motions with their split lists. Example: m2l protocol "
        "gen/ --real /data/KIT-ML --evaluator checkpoints/kit/text_mot_match --word-vectors glove/",
    )
    protocol.add_argument("generated", help="a folder of generated motions in the HumanML3D layout")
    protocol.add_argument("--real", required=True, help="the recorded motions: a folder in the HumanML3D layout")
    protocol.add_argument("--evaluator", required=True,
                          help="Guo et al.'s finest.tar (or its folder), or an evaluator run trained here")  # fmt: skip
    protocol.add_argument("--word-vectors", default=None, help="with Guo's evaluator: their GloVe folder")
    protocol.add_argument("--split", default="test", help="the recorded split of the Real row (default test)")
    protocol.add_argument("--repeats", type=int, default=20, help="repeats of each measure (default 20)")
    protocol.add_argument("--out", default="outputs/protocol", help="where protocol.json and protocol.md go")
    protocol.set_defaults(func=cmd_protocol)
