"""How well does the step reader read recorded motions, the ceiling of every step figure? It is fit
on the training split's recordings of a corpus with motions of several steps and reads the other
splits' recordings: the share read exactly (every step, in order), for motions of several steps
whose order training saw and whose order it kept out, and for motions of one action.

    python -m m2l_l2m.research.step_reading [PRESET] [SEED] [--paper-features]

PRESET defaults to ``small_steps``; the recordings carry the root block (velocity and turn rate of
the body) unless ``--paper-features``.
"""

from __future__ import annotations

import json
import time
from typing import Any


def step_reading(
    preset: str = "small_steps", seed: int = 0, root_features: bool = True, splits: tuple[str, ...] = ("val", "test"),
    data_root: str = "outputs/data",
) -> dict[str, Any]:  # fmt: skip
    """``{"preset", "seed", "fit_seconds", split: {group: {"n", "exact"}, "confused": [...]}}``, the
    groups ``seen``, ``held_out`` (several steps) and ``single`` (one action)."""
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.evaluation.kind_judging import recorded_steps, train_step_reader

    dm = MotionLanguageDataModule(source="synthetic", preset=preset, seed=seed, root_features=root_features,
                                  data_root=data_root, cache_dir=None)  # fmt: skip
    dm.setup()
    started = time.perf_counter()
    reader = train_step_reader(dm)
    out: dict[str, Any] = {"preset": preset, "seed": seed, "root_features": root_features,
                           "fit_seconds": round(time.perf_counter() - started, 1)}  # fmt: skip
    for split in splits:
        motions, _, truths = recorded_steps(dm, split)
        held = [bool((dm.corpus.meta[i].get("synthetic") or {}).get("held_out")) for i in dm.corpus.splits[split]]
        groups: dict[str, list[bool]] = {"seen": [], "held_out": [], "single": []}
        confused = []
        for motion, truth, is_held in zip(motions, truths, held, strict=True):
            read = reader.read(motion)
            group = "single" if len(truth) == 1 else "held_out" if is_held else "seen"
            groups[group].append(read == truth)
            if read != truth and len(confused) < 12:
                confused.append({"true": truth, "read": read})
        out[split] = {g: {"n": len(h), "exact": round(sum(h) / len(h), 4) if h else None} for g, h in groups.items()}
        out[split]["confused"] = confused
        out[split]["recorded_transitions"] = _recorded_jerk(dm, split, reader)
    return out


def _recorded_jerk(dm: Any, split: str, reader: Any) -> dict[str, Any]:
    """The jerk at the step boundaries of the split's recorded motions of several steps: at their
    true boundaries (the meta's spans) and at those the reader finds (the measure a generated motion
    gets): the baseline of the transitions' target."""
    import numpy as np

    from m2l_l2m.data.motion import downsample
    from m2l_l2m.metrics.step_reader import runs
    from m2l_l2m.metrics.transitions import boundaries, transition_jerk

    true, found = [], []
    for i in dm.corpus.splits[split]:
        steps = (dm.corpus.meta[i].get("synthetic") or {}).get("steps")
        if not steps:
            continue
        motion = downsample(dm.corpus.joints[i], dm.factor, 0).numpy()
        true.append(transition_jerk(motion, [s["span"][0] // dm.factor for s in steps[1:]]))
        lengths = [n for _, n in runs(reader.frame_kinds(motion), reader.min_run)]
        found.append(transition_jerk(motion, boundaries(lengths)))

    def mean(rows: list[dict], key: str) -> float | None:
        values = [r[key] for r in rows if r[key] is not None]
        return round(float(np.mean(values)), 3) if values else None

    return {"motions": len(true), "true_peak": mean(true, "peak"), "true_area": mean(true, "area"),
            "read_peak": mean(found, "peak"), "read_area": mean(found, "area")}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.step_reading [PRESET] [SEED] [--paper-features]",
                           (0, 2), flags=("--paper-features",))  # fmt: skip
    if args is None:
        return 2
    preset = args.positional[0] if args.positional else "small_steps"
    seed = int(args.positional[1]) if len(args.positional) > 1 else 0
    result = step_reading(preset, seed, root_features="paper_features" not in args.flags)
    print(json.dumps(result, indent=1))
    for split in ("val", "test"):
        r = result[split]
        print(f"{split}: several steps, seen orders {r['seen']['exact']} of {r['seen']['n']}, held-out orders "
              f"{r['held_out']['exact']} of {r['held_out']['n']}; one action {r['single']['exact']} of "
              f"{r['single']['n']} (read exactly)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
