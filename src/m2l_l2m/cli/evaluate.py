"""``m2l-eval``: a checkpoint's evaluation on the chosen splits (:mod:`m2l_l2m.evaluation`), printed
and written to ``results.json`` / ``results.md`` in the run folder.

    m2l-eval ckpt_path=outputs/make_train/<run>/m2l
    m2l-eval ckpt_path=outputs/make_train/<run>/l2m roundtrip.m2l_ckpt=outputs/make_train/<run>/m2l
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig

from m2l_l2m.checkpoints import CheckpointError, read_checkpoint_info, resolve_checkpoint_path
from m2l_l2m.cli.hydra_app import config_dir, require_values
from m2l_l2m.errors import ConfigError, M2LError
from m2l_l2m.evaluation.common import device_for

log = logging.getLogger("m2l_l2m.eval")
LISTINGS = {"m2l": "hypotheses.jsonl", "tokenizer": "codes.jsonl", "evaluator": "evaluator.jsonl"}


def evaluate(cfg: DictConfig, out_dir: Path) -> dict:
    """The evaluation of ``cfg.ckpt_path``'s kind of checkpoint; its results' dict.

    :raises CheckpointError: for a checkpoint of no known task.
    :raises ConfigError: for another synthetic corpus (``data.preset``, ``data.seed``) with a
        checkpoint other than a tokenizer's.
    """
    require_values(cfg)
    cfg.ckpt_path = str(resolve_checkpoint_path(cfg.ckpt_path))
    log.info("checkpoint: %s", cfg.ckpt_path)
    task = read_checkpoint_info(cfg.ckpt_path).get("task")
    other_corpus = [f"data.{key}" for key in ("preset", "seed") if cfg.data.get(key) is not None]
    if other_corpus and task != "tokenizer":
        # the other models read z-scores under their own training statistics and words of their own
        # vocabulary; only the tokenizer's evaluation converts the z-scores of another corpus
        raise ConfigError(f"{', '.join(other_corpus)}: another synthetic corpus is for a tokenizer's evaluation, "
                          f"not for a checkpoint of task {task!r} ({cfg.ckpt_path})")  # fmt: skip
    if task == "m2l":
        from m2l_l2m.evaluation.m2l import evaluate_m2l

        return evaluate_m2l(cfg, out_dir)
    if task in ("l2m", "l2m_tokens"):
        from m2l_l2m.evaluation.l2m import evaluate_l2m

        return evaluate_l2m(cfg, out_dir)
    if task == "tokenizer":
        from m2l_l2m.evaluation.tokenizer import evaluate_tokenizer

        return evaluate_tokenizer(cfg, out_dir, device_for(cfg.device))
    if task == "evaluator":
        from m2l_l2m.evaluation.protocol import evaluate_evaluator

        return evaluate_evaluator(cfg, out_dir, device_for(cfg.device))
    raise CheckpointError(f"{cfg.ckpt_path}: unknown task {task!r}")


@hydra.main(version_base="1.3", config_path=config_dir(), config_name="eval")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        results = evaluate(cfg, out_dir)
    except (M2LError, FileNotFoundError) as err:  # anything else shows its traceback
        sys.exit(f"m2l-eval: error: {err}")
    print((out_dir / "results.md").read_text())
    print(f"results: {out_dir / 'results.json'} (and results.md, {LISTINGS.get(results['task'], 'roundtrip.jsonl')})")
    for line in (results.get("protocol") or {}).get("units_warnings", []):
        print(f"m2l-eval: warning: {line}", file=sys.stderr)


if __name__ == "__main__":
    main()
