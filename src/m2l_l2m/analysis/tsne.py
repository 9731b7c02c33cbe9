"""Context vectors through t-SNE (paper section 5.5): one picture coloured by motion kind, one of the
walking motions coloured by direction."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from m2l_l2m.analysis.figures import pyplot, save_figure
from m2l_l2m.data.text import tokenize
from m2l_l2m.errors import UsageError

KEYWORD_KINDS = ("walk", "run", "wave", "wipe", "stir", "squat")
DIRECTION_WORDS = {"forward": "forward", "forwards": "forward", "backward": "backward", "backwards": "backward",
                   "left": "left", "right": "right", "circle": "circle"}  # fmt: skip


def keyword_kind(annotations: Sequence[str]) -> str:
    """A kind read from annotation keywords (for KIT-ML, which has no labels): walk, run, wave, wipe,
    stir, squat or other; the first keyword found in the first annotation that has one."""
    for text in annotations:
        for token in tokenize(text):
            for kind in KEYWORD_KINDS:
                if token.startswith(kind):
                    return kind
    return "other"


def keyword_direction(annotations: Sequence[str]) -> str | None:
    for text in annotations:
        for token in tokenize(text):
            if token in DIRECTION_WORDS:
                return DIRECTION_WORDS[token]
    return None


def labels_for(meta: dict[str, Any], annotations: Sequence[str]) -> tuple[str, str | None]:
    """(kind, direction) of a motion: the synthetic corpus's truth, else annotation keywords."""
    truth = meta.get("synthetic")
    if truth:
        return str(truth["kind"]), truth.get("direction")
    return keyword_kind(annotations), keyword_direction(annotations)


def embed(vectors: np.ndarray, seed: int = 0, perplexity: float = 30.0) -> np.ndarray:
    """[N, C] -> [N, 2] with scikit-learn's t-SNE; the perplexity is clamped below N (its requirement)."""
    from sklearn.manifold import TSNE

    n = vectors.shape[0]
    if n < 3:
        raise UsageError(f"t-SNE needs at least 3 context vectors, got {n}")
    return TSNE(n_components=2, perplexity=min(perplexity, n - 1.0), init="pca", random_state=seed).fit_transform(
        vectors
    )


def scatter(points: np.ndarray, labels: Sequence[str], title: str, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    names = sorted(set(labels))
    colours = plt.get_cmap("tab20" if len(names) > 10 else "tab10")
    for i, name in enumerate(names):
        mask = np.array([label == name for label in labels])
        ax.scatter(points[mask, 0], points[mask, 1], s=14, color=colours(i % colours.N), label=f"{name} ({mask.sum()})")
    ax.set_title(title, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(fontsize=7, loc="best", markerscale=1.5)
    return save_figure(fig, path)


@torch.no_grad()
def context_vectors(module: Any, datamodule: Any, split: str) -> tuple[np.ndarray, list[str]]:
    """[N, C] context vectors of a split and the motion ID of each: motions through a motion-to-language
    encoder (each motion once), sentences through a language-to-motion encoder (each annotation once)."""
    vectors, ids = [], []
    module.eval()
    device = next(module.parameters()).device
    if module.task == "m2l":
        for batch in datamodule.eval_dataloader(split, "motions", shard=False):
            vectors.append(module.model.encoder(batch.motion.to(device), batch.motion_lengths.to(device)))
            ids += batch.motion_ids
    else:
        for batch in datamodule.eval_dataloader(split, "annotations", shard=False):
            vectors.append(module.model.encoder(batch.words.to(device), batch.word_lengths.to(device)))
            ids += batch.motion_ids
    return torch.cat(vectors).cpu().numpy(), ids


def tsne_pictures(module: Any, datamodule: Any, split: str, out_dir: Path, seed: int = 0) -> list[Path]:
    """Write ``tsne_<task>_<split>_kind.png`` and, with enough walking motions, ``..._walk_direction.png``."""
    vectors, ids = context_vectors(module, datamodule, split)
    corpus = datamodule.corpus
    where = {m: i for i, m in enumerate(corpus.motion_ids)}
    labels = [labels_for(corpus.meta[where[m]], corpus.annotations[where[m]]) for m in ids]
    points = embed(vectors, seed)
    what = "motions" if module.task == "m2l" else "sentences"
    stem = f"tsne_{module.task}_{split}"
    written = [scatter(points, [k for k, _ in labels], f"t-SNE of the context vectors of {len(ids)} {split} "
                       f"{what}, by motion kind", out_dir / f"{stem}_kind.png")]  # fmt: skip
    walking = [i for i, (k, d) in enumerate(labels) if k == "walk" and d]
    if len(walking) >= 3:
        walk_points = embed(vectors[walking], seed)
        written.append(scatter(walk_points, [labels[i][1] for i in walking], f"t-SNE of {len(walking)} walking "
                               f"{what}, by direction", out_dir / f"{stem}_walk_direction.png"))  # fmt: skip
    return written
