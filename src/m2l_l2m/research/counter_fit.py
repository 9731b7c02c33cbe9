"""Seconds to fit the cycle counter (:class:`~m2l_l2m.metrics.motion_stats.CycleCounter`) on the
recorded training motions of a synthetic run's corpus, as ``m2l-eval`` and the token diagnostics fit
it:

    python -m m2l_l2m.research.counter_fit RUN [--repeats 3]
"""

from __future__ import annotations

import time


def counter_fit(path: str, repeats: int = 3) -> dict[str, float | int]:
    """Best-of-``repeats`` seconds for one fit, with the motions, the kinds fit and their mean fit
    accuracy (the share of training recordings the chosen rules read right)."""
    from m2l_l2m.evaluation.kind_judging import recorded_motions
    from m2l_l2m.evaluation.l2m import synthetic_counts
    from m2l_l2m.metrics.motion_stats import CycleCounter
    from m2l_l2m.research.runs import load_generator

    _, dm = load_generator(path)
    motions, kinds = recorded_motions(dm, "train")
    counts = synthetic_counts(dm.corpus, "train")
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        counter = CycleCounter().fit(motions, kinds, counts)
        times.append(time.perf_counter() - start)
    accuracy = sum(counter.fit_accuracy.values()) / max(1, len(counter.fit_accuracy))
    return {"seconds": min(times), "motions": len(motions), "kinds": len(counter.rules), "fit_accuracy": accuracy}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.counter_fit RUN [--repeats N]", (1, 1),
                           options={"--repeats": (int, 3)})  # fmt: skip
    if args is None:
        return 2
    repeats = args.options["repeats"]
    r = counter_fit(args.positional[0], repeats)
    print(f"cycle counter: {r['seconds']:.2f} s to fit {r['kinds']} kinds on {r['motions']} recorded motions "
          f"(best of {repeats}; fit accuracy {r['fit_accuracy']:.3f})")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
