"""Motion to language evaluated: BLEU per rank (paper table 2), baselines, intervals, captions, semantics."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from m2l_l2m.data.motion import downsample
from m2l_l2m.errors import ConfigError
from m2l_l2m.evaluation.common import (
    check_vocabulary,
    datamodule_for,
    device_for,
    load_m2l,
    progress_over,
    write_outputs,
)
from m2l_l2m.evaluation.reports import results_markdown
from m2l_l2m.metrics.baselines import most_frequent_sentence, nearest_neighbour_descriptions
from m2l_l2m.metrics.bleu import RankedBleu, corpus_bleu
from m2l_l2m.metrics.bleu_intervals import (
    bleu_interval,
    check_bootstrap,
    paired_ratio_interval,
    reference_agreement,
)
from m2l_l2m.metrics.captions import caption_metrics


def evaluate_m2l(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """BLEU per rank of the checkpoint's descriptions of each split's motions (paper table 2), the
    baselines, intervals and caption metrics; on the synthetic corpus what the descriptions name."""
    try:  # before the decoding, not after it
        check_bootstrap(cfg.bootstrap.level, cfg.bootstrap.resamples)
    except ValueError as error:
        raise ConfigError(f"bootstrap: {error}") from None
    device = device_for(cfg.device)
    module = load_m2l(cfg.ckpt_path, device)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    check_vocabulary(state["vocab"], dm.vocab.words, cfg.ckpt_path)
    module.configure_decoding(**OmegaConf.to_container(cfg.decoding))  # refused before any decoding
    width = module.decoding_config.width
    corpus = dm.corpus
    train_idx = corpus.splits["train"]
    train_annotations = [corpus.annotations[i] for i in train_idx]
    train_motions = [downsample(corpus.joints[i], dm.factor, dm.eval_offset) for i in train_idx]
    constant = most_frequent_sentence(train_annotations)
    results: dict[str, Any] = {"task": "m2l", "checkpoint": str(cfg.ckpt_path), "bleu": {}, "baselines": {}}
    results.update(uncertainty={}, captions={}, captions_nearest_neighbour={}, rouge_l={}, cider={})
    position = {motion_id: k for k, motion_id in enumerate(corpus.motion_ids)}
    train_position = {index: k for k, index in enumerate(train_idx)}
    semantic: dict[str, Any] = {}
    confusions: dict[str, Any] = {}
    lines = []
    for split in cfg.splits:
        bleu, ids, refs, rank1 = _describe_split(module, dm, split, device, lines)
        results["bleu"][split] = bleu.compute()
        indices = [position[i] for i in ids]
        queries = [downsample(corpus.joints[i], dm.factor, dm.eval_offset) for i in indices]
        exclude = [train_position[i] if split == "train" else None for i in indices]
        neighbours = nearest_neighbour_descriptions(queries, train_motions, train_annotations, exclude=exclude)
        results["baselines"][split] = {
            "most_frequent_sentence": corpus_bleu([constant] * len(ids), refs),
            "nearest_neighbour": corpus_bleu(neighbours, refs),
        }
        results["captions"][split] = caption_metrics(rank1, refs)
        results["captions_nearest_neighbour"][split] = caption_metrics(neighbours, refs)
        for key in ("rouge_l", "cider"):
            results[key][split] = results["captions"][split][key]
        nearest = results["baselines"][split]["nearest_neighbour"]
        results["uncertainty"][split] = bleu_uncertainty(rank1, neighbours, refs, cfg.bootstrap, nearest > 0)
        truths = [corpus.meta[i].get("synthetic") for i in indices]
        if truths and all(t is not None for t in truths):
            semantic[split], confusions[split], steps = _semantics(rank1, truths)
            if steps is not None:
                results.setdefault("step_accuracy", {})[split] = steps
    results["baselines"]["most_frequent_sentence_text"] = constant
    results["semantic_accuracy"] = semantic
    results["confusion"] = confusions
    write_outputs(out_dir, results, results_markdown(results, width), "hypotheses.jsonl", lines)
    return results


def _semantics(rank1: list[str], truths: list[dict[str, Any]]) -> tuple[dict, dict, dict | None]:
    """What the rank-1 descriptions name: the single-step motions' parameters (semantic accuracy and
    confusion tables) and, where the corpus has motions of several steps, whether their steps are
    named in order (seen and held-out orders apart; None without such motions)."""
    from m2l_l2m.data.synthetic import ATTRIBUTES, confusion, semantic_accuracy
    from m2l_l2m.data.synthetic.language import step_accuracy

    single = [(d, t) for d, t in zip(rank1, truths) if not t.get("steps")]
    texts, single_truths = [d for d, _ in single], [t for _, t in single]
    semantic = semantic_accuracy(texts, single_truths)
    confusions = {key: confusion(texts, single_truths, key) for key in ATTRIBUTES}
    steps = step_accuracy(rank1, truths) if len(single) < len(rank1) else None
    return semantic, confusions, steps


def _describe_split(
    module: Any, dm: Any, split: str, device: torch.device, lines: list[str]
) -> tuple[RankedBleu, list[str], list[list[str]], list[str]]:
    """Describe the split's motions: BLEU per rank, and per motion its id, references and rank-1
    description; the listing's lines are appended to ``lines``."""
    bleu = RankedBleu(module.decoding_config.width)
    ids, refs, rank1 = [], [], []
    for batch in progress_over(dm.eval_dataloader(split, "motions"), f"{split}: describing"):
        ranked = module.describe(batch.motion.to(device), batch.motion_lengths.to(device))
        bleu.update([[d.text for d in r] for r in ranked], batch.references)
        for motion_id, references, r in zip(batch.motion_ids, batch.references, ranked):
            ids.append(motion_id)
            refs.append(references)
            rank1.append(r[0].text)
            hypotheses = [{"text": d.text, "log_prob": d.log_prob} for d in r]
            lines.append(json.dumps({"id": motion_id, "split": split, "references": references,
                                     "hypotheses": hypotheses}))  # fmt: skip
    return bleu, ids, refs, rank1


def bleu_uncertainty(
    rank1: list[str], neighbours: list[str], references: list[list[str]], bootstrap: DictConfig,
    has_baseline: bool,
) -> dict[str, Any]:  # fmt: skip
    """Rank-1 BLEU and its ratio to the nearest neighbour with bootstrap intervals over the split's
    motions, and the references' agreement with each other (``m2l_l2m.metrics.bleu_intervals``).

    :param has_baseline: the nearest neighbour's BLEU is above 0 (else there is no ratio).
    """
    if not rank1:
        return {}
    options = {"resamples": bootstrap.resamples, "level": bootstrap.level, "seed": bootstrap.seed}
    ratio = paired_ratio_interval(rank1, neighbours, references, **options) if has_baseline else None
    return {
        "level": bootstrap.level,
        "resamples": bootstrap.resamples,
        "bleu_rank1": bleu_interval(rank1, references, **options).as_dict(),
        "vs_nearest_neighbour": ratio.as_dict() if ratio else None,
        "reference_agreement": reference_agreement(references, rank1),
    }
