"""Where a motion-to-language decoder with attention looks: the rank-1 description of one motion,
and a heat map of its attention weights, words against motion steps (as the attention papers show)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from m2l_l2m.analysis.figures import pyplot, save_figure


@torch.no_grad()
def attention_map(module, motion: torch.Tensor, rate: float = 10.0) -> dict:  # noqa: ANN001 - an M2LModule
    """The rank-1 description of one motion [T, F] (z-scored, 10 Hz, flag included) and its attention.

    :return: ``{"words": [w_1, ..., "<eos>"], "weights": [L, T] array (row k: while writing word k),
        "description": text, "log_prob": float, "seconds": T / rate}``.
    """
    model = module.model.eval()
    batch, lengths = motion[None], torch.tensor([motion.shape[0]])
    best = module.describe(batch, lengths, width=module.decoding_config.width)[0][0]
    ids = module.vocab.encode(best.text.split())  # SOS w_1 ... w_n EOS
    words_in = torch.tensor([ids[:-1]])
    weights = model.attention_weights(batch, lengths, words_in)[0].numpy()
    words = [*best.text.split(), "<eos>"]
    return {"words": words, "weights": weights, "description": best.text, "log_prob": best.log_prob,
            "seconds": motion.shape[0] / rate}  # fmt: skip


def plot_attention(result: dict, path: str | Path, title: str = "", rate: float = 10.0) -> Path:
    """A heat map: one row per written word, one column per motion step (time in seconds)."""
    plt = pyplot()
    weights = np.asarray(result["weights"])
    rows, steps = weights.shape
    fig, ax = plt.subplots(figsize=(min(14, 2 + steps * 0.12), 1.2 + rows * 0.32))
    image = ax.imshow(weights, aspect="auto", cmap="viridis", interpolation="nearest",
                      extent=(0, steps / rate, rows - 0.5, -0.5))  # fmt: skip
    ax.set_yticks(range(rows), result["words"], fontsize=8)
    ax.set_xlabel("motion time [s]")
    fig.colorbar(image, ax=ax, fraction=0.03, label="attention weight")
    return save_figure(fig, path, title or f'"{result["description"]}" (log p {result["log_prob"]:.2f})', dpi=100)
