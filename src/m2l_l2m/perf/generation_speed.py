"""Seconds to generate W ranked motions for a batch of test sentences, for any language-to-motion
checkpoints (the mixture-density model and the token model alike), in the same process:
``m2l bench speed RUN [RUN ...] [--sentences 64] [--repeats 3]``."""

from __future__ import annotations

import time


def generation_speed(path: str, sentences: int = 64, repeats: int = 3) -> dict[str, float | int | str]:
    """Best-of-``repeats`` seconds for one batch of ``sentences`` test sentences of the checkpoint's
    own corpus, after a warm-up; ``motions_per_s`` counts every rank."""
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.evaluation.common import datamodule_for
    from m2l_l2m.lit.loading import load_module

    module = load_module(resolve_checkpoint_path(path), "l2m")
    dm = datamodule_for(module.hparams.data_state["data_config"], {}, sentences)
    batch = next(iter(dm.eval_dataloader("test", "annotations")))
    module.generate(batch.words[:4], batch.word_lengths[:4])  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = module.generate(batch.words, batch.word_lengths)
        times.append(time.perf_counter() - start)
    best, n, width = min(times), batch.words.shape[0], result.frames.shape[1]
    return {"model": module.task, "sentences": n, "width": width, "seconds": best, "motions_per_s": n * width / best}
