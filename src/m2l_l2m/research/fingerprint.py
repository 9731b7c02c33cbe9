"""A seeded fingerprint of language-to-motion training and generation, to check that a refactor
changes no figure: run it on two commits and compare the JSON files to the last digit.

    python -m m2l_l2m.research.fingerprint outputs/fingerprint-new.json

Each configuration (the paper's model, and ``experiment=synthetic_l2m``'s options at a small size)
trains 4 batches of the ``tiny`` synthetic corpus with a fixed seed, deterministically, then
generates 3 ranked motions for a test batch; the file holds the losses, the generated frames' sum,
the ranks' scores and lengths.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

CONFIGS = {
    "paper": ({}, {}, {}),
    "synthetic_l2m": ({"reduction": 10, "feed_previous": False, "duration_head": True, "progress_input": True},
                      {"beta_nll": 0.5}, {"end": "duration", "samples": 8}),
}  # fmt: skip
SMALL = {"encoder_units": 16, "decoder_layers": 2, "decoder_units": 32, "components": 4}


def fingerprint(data_root: str = "outputs/data") -> dict[str, dict]:
    """{configuration: {val_loss, train_loss, frames_sum, scores, lengths}}."""
    import lightning as L

    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.data.synthetic import ensure_release
    from m2l_l2m.lit.l2m_module import L2MModule

    release = ensure_release("tiny", 0, data_root)
    out = {}
    for name, (net, extra, generation) in CONFIGS.items():
        L.seed_everything(42, workers=True)
        dm = MotionLanguageDataModule(source="kitml", path=str(release), cache_dir=None, batch_size=16,
                                      train_offsets=[0, 5])  # fmt: skip
        dm.setup()
        module = L2MModule(dm.checkpoint_state(), net={**SMALL, **net},
                           generation={"width": 3, "max_length": 40, **generation}, **extra)  # fmt: skip
        trainer = L.Trainer(max_epochs=1, limit_train_batches=4, limit_val_batches=2, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False, deterministic=True,
                            accelerator="cpu")  # fmt: skip
        trainer.fit(module, datamodule=dm)
        batch = next(iter(dm.eval_dataloader("test", "annotations")))
        result = module.generate(batch.words, batch.word_lengths)
        out[name] = {
            "val_loss": float(trainer.callback_metrics["val/loss"]),
            "train_loss": float(trainer.callback_metrics["train/loss_epoch"]),
            "frames_sum": float(result.frames.double().sum()),
            "scores": result.scores.tolist(),
            "lengths": result.lengths.tolist(),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.fingerprint OUT.json", (1, 1))
    if args is None:
        return 2
    result = fingerprint()
    Path(args.positional[0]).write_text(json.dumps(result, indent=1))
    for name, row in result.items():
        print(f"{name}: val/loss {row['val_loss']!r}, frames sum {row['frames_sum']!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
