"""The independent judge's data: the recorded motions of a split with their true kinds (synthetic
corpus), and the random forest of :mod:`m2l_l2m.metrics.kind_judge` fit on the training split's."""

from __future__ import annotations

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.motion import downsample
from m2l_l2m.metrics.attribute_judge import AttributeJudge
from m2l_l2m.metrics.kind_judge import KindJudge
from m2l_l2m.metrics.step_reader import StepReader


def synthetic_kinds(corpus, indices: list[int]) -> list[str] | None:  # noqa: ANN001 - PreparedCorpus
    """The true kinds of the corpus's motions at ``indices`` (synthetic data), else None."""
    truths = [corpus.meta[i].get("synthetic") for i in indices]
    if not truths or any(t is None for t in truths):
        return None
    return [t["kind"] for t in truths]


def is_one_action(kind: str) -> bool:
    """Whether a synthetic motion's ``kind`` is one action (a motion of several steps: ``walk+turn``)."""
    return "+" not in kind


def recorded_motions(dm: MotionLanguageDataModule, split: str, offsets: tuple[int, ...] = (0,)):  # noqa: ANN201
    """The split's recorded motions (z-scored joints at 10 Hz, numpy [T, J]) and their true kinds."""
    corpus = dm.corpus
    indices = corpus.splits[split]
    kinds = synthetic_kinds(corpus, indices) or []
    motions = [downsample(corpus.joints[i], dm.factor, o).numpy() for i in indices for o in offsets]
    return motions, [k for k in kinds for _ in offsets]


def train_kind_judge(dm: MotionLanguageDataModule, columns: int | None = None) -> KindJudge:
    """The independent judge: a random forest on the training split's recorded motions of one action
    (2 offsets), so that it names one of the 15 kinds.

    :param columns: only the first ``columns`` features (the joints of a model with a root block,
        so that it judges the joint angles alone); None: all.
    """
    motions, kinds = recorded_motions(dm, "train", offsets=(0, 5))
    one = [i for i, kind in enumerate(kinds) if is_one_action(kind)]
    return KindJudge().fit([motions[i][:, :columns] for i in one], [kinds[i] for i in one])


def frame_kinds(truth: dict, frames: int, factor: int = 10, offset: int = 0) -> list[str]:
    """The kind of each of a recorded motion's ``frames`` frames after down-sampling by ``factor``
    from ``offset``: its kind throughout for one action; for several steps the step whose span (in
    the 100 Hz frames of the meta) holds the frame, the later one where two overlap, the first step's
    before it and the last step's after it."""
    steps = truth.get("steps")
    if not steps:
        return [str(truth["kind"])] * frames
    out = []
    for t in range(frames):
        original = offset + t * factor
        inside = [s["kind"] for s in steps if s["span"][0] <= original < s["span"][1]]
        if inside:
            out.append(str(inside[-1]))
        else:
            out.append(str(steps[0]["kind"] if original < steps[0]["span"][0] else steps[-1]["kind"]))
    return out


def recorded_steps(dm: MotionLanguageDataModule, split: str, offsets: tuple[int, ...] = (0,)):  # noqa: ANN201
    """The split's recorded motions (numpy [T, F]), their kinds frame by frame (:func:`frame_kinds`)
    and their true steps in order (``["walk", "turn"]``; one kind for one action), synthetic corpus."""
    corpus = dm.corpus
    motions, labels, steps = [], [], []
    for i in corpus.splits[split]:
        truth = corpus.meta[i].get("synthetic")
        if truth is None:
            raise ValueError(f"motion {corpus.motion_ids[i]} has no synthetic truth: the steps need the generator's")
        for offset in offsets:
            motion = downsample(corpus.joints[i], dm.factor, offset).numpy()
            motions.append(motion)
            labels.append(frame_kinds(truth, len(motion), dm.factor, offset))
            steps.append([s["kind"] for s in truth["steps"]] if truth.get("steps") else [str(truth["kind"])])
    return motions, labels, steps


def train_step_reader(dm: MotionLanguageDataModule) -> StepReader:
    """The step reader fit on the training split's recorded motions (2 offsets)."""
    motions, labels, _ = recorded_steps(dm, "train", offsets=(0, 5))
    return StepReader().fit(motions, labels)


def recorded_attribute_examples(dm: MotionLanguageDataModule, split: str, offsets: tuple[int, ...] = (0,)):  # noqa: ANN201
    """The split's recorded motions of one action and the steps of its motions of several steps (each
    cut at its span, :func:`~m2l_l2m.data.step_clauses.step_bounds`), as numpy [T, F] at 10 Hz, with
    their kinds and ``{"side", "direction"}`` (synthetic corpus)."""
    from m2l_l2m.data.step_clauses import step_bounds

    corpus = dm.corpus
    motions, kinds, attributes = [], [], []
    for i in corpus.splits[split]:
        truth = corpus.meta[i].get("synthetic")
        if truth is None:
            raise ValueError(
                f"motion {corpus.motion_ids[i]} has no synthetic truth: the attributes need the generator's"
            )
        steps = truth.get("steps") or [truth]
        frames = corpus.joints[i].shape[0]
        bounds = step_bounds([s["span"] for s in truth["steps"]], frames) if truth.get("steps") else [(0, frames)]
        for offset in offsets:
            motion = downsample(corpus.joints[i], dm.factor, offset).numpy()
            for step, (start, end) in zip(steps, bounds):
                a, b = max(0, -(-(start - offset) // dm.factor)), max(1, -(-(end - offset) // dm.factor))
                if b - a >= 2:
                    motions.append(motion[a:b])
                    kinds.append(str(step["kind"]))
                    attributes.append({"side": step.get("side"), "direction": step.get("direction")})
    return motions, kinds, attributes


def train_attribute_judge(dm: MotionLanguageDataModule) -> AttributeJudge:
    """The judge of a step's side and direction fit on the training split's recorded motions and
    steps (2 offsets)."""
    return AttributeJudge().fit(*recorded_attribute_examples(dm, "train", offsets=(0, 5)))
