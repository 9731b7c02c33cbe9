"""One example per ``m2l`` command, shown at the end of its ``--help``.

``<run>`` is a ``make train`` folder (``outputs/make_train/<date>``); every command that takes a
checkpoint also takes a run folder (its best checkpoint)."""

from __future__ import annotations

import argparse

EXAMPLES = {
    "data stats": "m2l data stats /data/2016-10-10.zip",
    "data prepare": "m2l data prepare /data/2016-10-10.zip --cache-dir outputs/cache",
    "data export-humanml3d": "m2l data export-humanml3d /data/2016-10-10.zip --out outputs/KIT-ML-h3d",
    "data synth": "m2l data synth --preset small --out outputs/data/small",
    "generate": 'm2l generate <run>/l2m_tokens "a person walks forward" --render --describe <run>/m2l_root',
    "describe": "m2l describe <run>/m2l motion_mmm.xml",
    "render": "m2l render motion_mmm.xml --strip 8 --out strip.png",
    "compare": "m2l compare <run>/l2m/eval <run>/l2m_tokens/eval --names mixture tokens --out comparison.md",
    "seeds": "m2l seeds outputs/seeds/<date>/seed0 outputs/seeds/<date>/seed1 outputs/seeds/<date>/seed2",
    "analyze tsne": "m2l analyze tsne <run>/m2l --split test",
    "analyze generation": "m2l analyze generation <run>/l2m --split test --max-sentences 64",
    "analyze oracle-gap": "m2l analyze oracle-gap <run>/m2l",
    "analyze context-probe": "m2l analyze context-probe <run>/m2l",
    "analyze attention": "m2l analyze attention <run>/m2l_attention motion_mmm.xml",
    "analyze curves": "m2l analyze curves <run>/m2l",
    "protocol": "m2l protocol gen/ --real /data/KIT-ML --evaluator text_mot_match/ --word-vectors glove/",
    "sweep summary": "m2l sweep summary outputs/multirun/<date>/<time>",
    "bench decode": "m2l bench decode --batch 64 --beam 5",
    "bench generate": "m2l bench generate --ckpt <run>/l2m --batch 16",
    "bench speed": "m2l bench speed <run>/l2m <run>/l2m_tokens",
    "bench train": "m2l bench train --task m2l --batch 64",
    "bench demo": "m2l bench demo --clients 4 --calls 12 --max-workdir-mb 4",
    "demo": "m2l demo --host 0.0.0.0 --max-workdir-mb 300",
}


def leaf_parsers(parser: argparse.ArgumentParser, prefix: str = "") -> dict[str, argparse.ArgumentParser]:
    """Every command's parser under ``parser``, by its words (``"data stats"``)."""
    found = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                path = f"{prefix} {name}".strip()
                found.update(leaf_parsers(sub, path) or {path: sub})
    return found


def add_examples(parser: argparse.ArgumentParser) -> None:
    """Each command's example as the epilog of its ``--help`` (kept where a command has its own)."""
    for path, sub in leaf_parsers(parser).items():
        if path in EXAMPLES and not sub.epilog:
            sub.epilog = f"example:\n  {EXAMPLES[path]}"
            sub.formatter_class = argparse.RawDescriptionHelpFormatter
