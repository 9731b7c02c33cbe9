"""Seconds to fit the cycle counter (:class:`~m2l_l2m.analysis.motion_stats.CycleCounter`) on the
recorded training motions of a synthetic run's corpus, as ``m2l-eval`` and the token diagnostics fit
it:

    python -m m2l_l2m.perf.counter_fit RUN [--repeats 3]
"""

from __future__ import annotations

import argparse
import time


def counter_fit(path: str, repeats: int = 3) -> dict[str, float | int]:
    """Best-of-``repeats`` seconds for one fit, with the motions, the kinds fit and their mean fit
    accuracy (the share of training recordings the chosen rules read right)."""
    from m2l_l2m.analysis.generation import recorded_motions
    from m2l_l2m.analysis.motion_stats import CycleCounter
    from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.evaluation.l2m import synthetic_counts

    module = load_module(resolve_checkpoint_path(path), "l2m")
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, 64)
    motions, kinds = recorded_motions(dm, "train")
    counts = synthetic_counts(dm.corpus, "train")
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        counter = CycleCounter().fit(motions, kinds, counts)
        times.append(time.perf_counter() - start)
    accuracy = sum(counter.fit_accuracy.values()) / max(1, len(counter.fit_accuracy))
    return {"seconds": min(times), "motions": len(motions), "kinds": len(counter.rules), "fit_accuracy": accuracy}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="a language-to-motion checkpoint or run folder of the synthetic corpus")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    r = counter_fit(args.run, args.repeats)
    print(f"cycle counter: {r['seconds']:.2f} s to fit {r['kinds']} kinds on {r['motions']} recorded motions "
          f"(best of {args.repeats}; fit accuracy {r['fit_accuracy']:.3f})")  # fmt: skip


if __name__ == "__main__":
    main()
