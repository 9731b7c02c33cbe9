"""What the research diagnostics share: loading a language-to-motion run with its corpus, and one
command-line reader (positional arguments, ``--flag``, ``--option VALUE`` and ``KEY=VALUE``
generation overrides)."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from typing import Any


def load_generator(run: str, batch_size: int = 64) -> tuple[Any, Any]:
    """A language-to-motion checkpoint or run folder -> (its LightningModule in eval mode, the
    DataModule of the corpus it was trained on, set up, with ``batch_size``)."""
    module, dm = _load_with_corpus(run, "l2m", batch_size)
    if hasattr(module, "adopt_clause_openers"):  # the token model
        module.adopt_clause_openers(dm.checkpoint_state())
    return module, dm


def load_run(run: str, batch_size: int = 64) -> tuple[Any, Any]:
    """:func:`load_generator` for a checkpoint or run folder of any task (a token model's clause
    openers adopted)."""
    module, dm = _load_with_corpus(run, None, batch_size)
    if hasattr(module, "adopt_clause_openers"):
        module.adopt_clause_openers(dm.checkpoint_state())
    return module, dm


def run_tokenizer(module: Any) -> Any:
    """The motion tokenizer of a loaded run: a token model's frozen one, or a tokenizer run's own."""
    return module.tokenizer if hasattr(module, "generate") else module.model


def load_describer(run: str, batch_size: int = 64) -> tuple[Any, Any]:
    """:func:`load_generator` for a motion-to-language checkpoint or run folder."""
    return _load_with_corpus(run, "m2l", batch_size)


def _load_with_corpus(run: str, task: str | None, batch_size: int) -> tuple[Any, Any]:
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.lit.loading import load_module

    module = load_module(resolve_checkpoint_path(run), task).eval()
    return module, datamodule_for(module.hparams.data_state["data_config"], {}, batch_size)


def load_synthetic_run(run: str) -> tuple[Any, Any, Any]:
    """:func:`load_generator`'s module and DataModule, and the cycle counter fit on the recorded
    training motions (as ``m2l-eval`` fits it). Synthetic corpus only."""
    from m2l_l2m.evaluation.kind_judging import recorded_motions
    from m2l_l2m.evaluation.l2m import synthetic_counts
    from m2l_l2m.metrics.motion_stats import CycleCounter

    module, dm = load_generator(run)
    train_motions, train_kinds = recorded_motions(dm, "train")
    return module, dm, CycleCounter().fit(train_motions, train_kinds, synthetic_counts(dm.corpus, "train"))


def parse_setting(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (key, value): numbers, true/false and null as JSON reads them, else the word."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise ValueError(f"a setting is KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value  # a word: strategy=beam


@dataclass
class Arguments:
    """A diagnostic's command line: ``positional`` in order, ``flags`` given, ``options`` by name
    (without the dashes, ``-`` as ``_``) and ``settings`` (the ``KEY=VALUE`` overrides)."""

    positional: list[str]
    flags: set[str] = field(default_factory=set)
    options: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)


def parse_arguments(
    argv: list[str] | None, usage: str, positional: tuple[int, int] = (1, 1),
    flags: tuple[str, ...] = (), options: dict[str, tuple[type, Any]] | None = None, settings: bool = False,
) -> Arguments | None:  # fmt: skip
    """Reads ``argv`` (``sys.argv[1:]`` when None); on a bad command line prints ``usage: USAGE`` (and
    what is wrong) to stderr and returns None.

    :param positional: the fewest and most positional arguments; :param flags: ``--name`` switches;
    :param options: ``{"--name": (type, default)}`` taking one value; :param settings: whether
        ``KEY=VALUE`` arguments are read (else a ``=`` is a positional's).
    """
    args = sys.argv[1:] if argv is None else list(argv)
    options = options or {}
    parsed = Arguments([], options={name.lstrip("-").replace("-", "_"): d for name, (_, d) in options.items()})
    problem = None
    rest = iter(args)
    for arg in rest:
        if arg in flags:
            parsed.flags.add(arg.lstrip("-").replace("-", "_"))
        elif arg in options:
            kind = options[arg][0]
            try:
                parsed.options[arg.lstrip("-").replace("-", "_")] = kind(next(rest))
            except (StopIteration, ValueError):
                problem = f"{arg} takes one {kind.__name__} value"
        elif arg.startswith("--"):
            problem = f"unknown option {arg}"
        elif settings and "=" in arg:
            try:
                key, value = parse_setting(arg)
            except ValueError as err:
                problem = str(err)
            else:
                parsed.settings[key] = value
        else:
            parsed.positional.append(arg)
    low, high = positional
    if problem is None and not low <= len(parsed.positional) <= high:
        problem = f"{len(parsed.positional)} arguments, {low}{f' to {high}' if high > low else ''} expected"
    if problem is not None:
        print(f"usage: {usage}\n{problem}", file=sys.stderr)
        return None
    return parsed
