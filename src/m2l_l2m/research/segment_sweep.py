"""Which segmentation settings should a describer's step head cut with? Each run's step head cuts
the split's motions of several steps under every combination of the settings given (the shortest
step in 10 Hz frames, the penalty per step and, for the two heads together, the start logit's
weight), each piece is described (``decoding.steps=segments``) and the descriptions are read as
``m2l-eval`` reads them; per combination the share cut right and the steps named in order (seen
and held-out orders) on each run, and their means over the runs. Choose on ``val``, then read
``test`` once at the chosen setting: the head's training does not depend on them, so no run
is trained again.

    python -m m2l_l2m.research.segment_sweep M2L_RUN [M2L_RUN ...] [--split val]
        [--shortest 6,8,10] [--penalty 10,20,30] [--start-weight 0.5,1,2]

An option left out keeps each head's own value.
"""

from __future__ import annotations

import itertools
import json
import sys
from typing import Any

OPTIONS = {"shortest": int, "penalty": float, "start_weight": float}
"""The settings swept, each with its type (:data:`~m2l_l2m.research.step_probe.SETTINGS`)."""


def setting_grid(values: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Every combination of ``values`` (a name to the values it takes), in the order given.

    >>> setting_grid({"shortest": [6, 8], "penalty": [20.0]})
    [{'shortest': 6, 'penalty': 20.0}, {'shortest': 8, 'penalty': 20.0}]
    >>> setting_grid({})
    [{}]
    """
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


def sweep_run(run: str, split: str, grid: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One describer's figures under each setting of ``grid``: per setting ``{"cuts_right",
    "seen", "held_out"}`` (shares; ``None`` where the split has no motion of that kind of order).

    :raises ValueError: for a describer without a step head, or a setting its head does not have.
    """
    from m2l_l2m.evaluation.common import progress_over
    from m2l_l2m.research.runs import load_describer
    from m2l_l2m.research.segment_describe import learnt_cuts, several_step_motions
    from m2l_l2m.research.step_probe import set_segmentation

    module, dm = load_describer(run)
    head = module.model.step_head
    if head is None:
        raise ValueError(f"{run}: the describer has no step head (model.net.step_head) to cut with")
    motions, truths, _ = several_step_motions(dm, split)
    whole = module.describe_many(motions, steps="whole")
    own = {name: getattr(head, name) for name in OPTIONS if hasattr(head, name)}
    rows = []
    for setting in progress_over(grid, f"{run}: {len(grid)} settings"):
        set_segmentation(head, {**own, **setting})
        summary, _, _ = learnt_cuts(module, motions, whole, truths, dm.factor)
        learnt = summary["learnt"]
        named = {o: (learnt[o]["in_order"] if learnt[o]["n"] else None) for o in ("seen", "held_out")}
        rows.append({"cuts_right": summary["cuts_right"], **named})
    set_segmentation(head, own)
    return rows


def mean_rows(per_run: list[list[dict[str, Any]]], grid: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per setting its figures on each run and their means over the runs (None left out).

    >>> row = mean_rows([[{"seen": 0.8}], [{"seen": 1.0}]], [{"penalty": 20.0}])[0]
    >>> row["setting"], row["runs"], row["mean"], row["lowest"]
    ({'penalty': 20.0}, [{'seen': 0.8}, {'seen': 1.0}], {'seen': 0.9}, {'seen': 0.8})
    """
    out = []
    for k, setting in enumerate(grid):
        rows = [figures[k] for figures in per_run]
        names = list(rows[0])
        values = {n: [r[n] for r in rows if r[n] is not None] for n in names}
        out.append({"setting": setting, "runs": rows,
                    "mean": {n: (round(sum(v) / len(v), 4) if v else None) for n, v in values.items()},
                    "lowest": {n: (min(v) if v else None) for n, v in values.items()}})  # fmt: skip
    return out


def parse_values(text: str, kind: type) -> list[Any]:
    """``"6,8,10"`` -> ``[6, 8, 10]`` of ``kind``.

    >>> parse_values("0.5,1", float)
    [0.5, 1.0]
    """
    return [kind(v) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = ("python -m m2l_l2m.research.segment_sweep M2L_RUN [M2L_RUN ...] [--split val] "
             "[--shortest 6,8,10] [--penalty 10,20,30] [--start-weight 0.5,1,2]")  # fmt: skip
    options = {"--split": (str, "val"), **{f"--{n.replace('_', '-')}": (str, None) for n in OPTIONS}}
    args = parse_arguments(argv, usage, (1, 64), options=options)
    if args is None:
        return 2
    try:
        values = {n: parse_values(args.options[n], kind) for n, kind in OPTIONS.items() if args.options[n]}
    except ValueError as err:
        print(f"usage: {usage}\n{err}", file=sys.stderr)
        return 2
    grid = setting_grid(values)
    split = args.options["split"]
    per_run = [sweep_run(run, split, grid) for run in args.positional]
    print(json.dumps({"split": split, "runs": args.positional, "settings": mean_rows(per_run, grid)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
