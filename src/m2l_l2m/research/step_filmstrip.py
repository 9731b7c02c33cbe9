"""A filmstrip of a motion of several steps as a language-to-motion run writes it, beside its
recording: the sentence of a test motion of several steps (the first with three steps, or the
motion named), the rank-1 generated motion with the steps the step reader finds in it, and the
recorded motion with its true steps from the corpus's meta, each step's span on a timeline under
its row.

    python -m m2l_l2m.research.step_filmstrip L2M_RUN OUT.png [MOTION_ID] [--frames N]
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def _pick(dm: Any, motion_id: str | None) -> tuple[Any, int]:
    """The test batch (annotations) and row of ``motion_id``'s first caption, or of the first
    test motion of three steps."""
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    for batch in dm.eval_dataloader("test", "annotations", shard=False):
        for row, found in enumerate(batch.motion_ids):
            steps = (dm.corpus.meta[position[found]].get("synthetic") or {}).get("steps") or []
            if (motion_id is None and len(steps) == 3) or found == motion_id:
                return batch, row
    raise SystemExit(f"no test motion {'of three steps' if motion_id is None else motion_id} in this corpus")


def step_filmstrip(run: str, out: str, motion_id: str | None = None, frames: int = 10) -> dict[str, Any]:
    """Writes ``out``; returns the sentence, the recorded and the generated steps (label, start s, end s)."""
    from m2l_l2m.analysis.render import StepSpan, clip_from_mmm, render_filmstrip
    from m2l_l2m.data.mmm import read_mmm
    from m2l_l2m.decoding.generate import to_mmm, to_radians
    from m2l_l2m.evaluation.kind_judging import train_step_reader
    from m2l_l2m.metrics.step_reader import runs
    from m2l_l2m.research.runs import load_generator

    module, dm = load_generator(run)
    batch, row = _pick(dm, motion_id)
    motion_id, sentence = batch.motion_ids[row], batch.texts[row]
    truth = dm.corpus.meta[dm.corpus.motion_ids.index(motion_id)]["synthetic"]
    recorded = read_mmm(Path(dm.release_path()) / f"{motion_id}_mmm.xml")
    true_steps = tuple(StepSpan(s["kind"], s["span"][0] / recorded.frame_rate, s["span"][1] / recorded.frame_rate)
                       for s in truth["steps"])  # fmt: skip
    result = module.generate(batch.words[row : row + 1], batch.word_lengths[row : row + 1])
    n = int(result.lengths[0, 0])
    reader = train_step_reader(dm)
    found, start, read = runs(reader.frame_kinds(result.frames[0, 0, :n, :-1].cpu().numpy()), reader.min_run), 0, []
    for kind, length in found:
        read.append(StepSpan(kind, start / 10.0, (start + length) / 10.0))
        start += length
    generated = clip_from_mmm(to_mmm(to_radians(result.frames[0, 0], n, module.norm), module.layout))
    generated.title = f'generated, rank 1 ({n / 10:.1f} s): "{sentence}"; steps as the step reader reads them'
    generated.steps = tuple(read)
    real = clip_from_mmm(recorded, f"recorded {motion_id} ({recorded.duration:.1f} s): its true steps")
    real.steps = true_steps
    render_filmstrip([generated, real], out, frames=frames)
    as_rows = lambda spans: [[s.label, round(s.start, 2), round(s.end, 2)] for s in spans]  # noqa: E731
    return {"motion": motion_id, "sentence": sentence, "recorded": as_rows(true_steps), "generated": as_rows(read),
            "out": out}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    usage = "python -m m2l_l2m.research.step_filmstrip L2M_RUN OUT.png [MOTION_ID] [--frames N]"
    args = parse_arguments(argv, usage, (2, 3), options={"--frames": (int, 10)})
    if args is None:
        return 2
    print(json.dumps(step_filmstrip(*args.positional, frames=args.options["frames"]), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
