"""The independent judge's data: the recorded motions of a split with their true kinds (synthetic
corpus), and the random forest of :mod:`m2l_l2m.metrics.kind_judge` fit on the training split's."""

from __future__ import annotations

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.motion import downsample
from m2l_l2m.metrics.kind_judge import KindJudge


def synthetic_kinds(corpus, indices: list[int]) -> list[str] | None:  # noqa: ANN001 - PreparedCorpus
    """The true kinds of the corpus's motions at ``indices`` (synthetic data), else None."""
    truths = [corpus.meta[i].get("synthetic") for i in indices]
    if not truths or any(t is None for t in truths):
        return None
    return [t["kind"] for t in truths]


def recorded_motions(dm: MotionLanguageDataModule, split: str, offsets: tuple[int, ...] = (0,)):  # noqa: ANN201
    """The split's recorded motions (z-scored joints at 10 Hz, numpy [T, J]) and their true kinds."""
    corpus = dm.corpus
    indices = corpus.splits[split]
    kinds = synthetic_kinds(corpus, indices) or []
    motions = [downsample(corpus.joints[i], dm.factor, o).numpy() for i in indices for o in offsets]
    return motions, [k for k in kinds for _ in offsets]


def train_kind_judge(dm: MotionLanguageDataModule, columns: int | None = None) -> KindJudge:
    """The independent judge: a random forest on the training split's recorded motions (2 offsets).

    :param columns: only the first ``columns`` features (the joints of a model with a root block,
        so that it judges the joint angles alone); None: all.
    """
    motions, kinds = recorded_motions(dm, "train", offsets=(0, 5))
    return KindJudge().fit([m[:, :columns] for m in motions], kinds)
