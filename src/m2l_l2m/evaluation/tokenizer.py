"""A tokenizer evaluated: how well each split's motions come back from their tokens, codebook use, and
(with ``roundtrip.m2l_ckpt``) what a describer makes of the reconstructions."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from m2l_l2m.checkpoints import resolve_checkpoint_path
from m2l_l2m.evaluation.common import datamodule_for, write_outputs
from m2l_l2m.evaluation.reports import tokenizer_markdown
from m2l_l2m.lit.l2m_module import reader_input
from m2l_l2m.lit.loading import load_module
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.metrics.bleu_intervals import bleu_from_statistics, bleu_statistics, paired_ratio_interval
from m2l_l2m.metrics.motion_stats import compare_by_kind
from m2l_l2m.metrics.reconstruction import ReconstructionErrors
from m2l_l2m.models.quantizer import perplexity


def evaluate_tokenizer(cfg: DictConfig, out_dir: Path, device: torch.device) -> dict[str, Any]:
    """Reconstruction per split (each motion once, at the evaluation offset): the errors of
    :class:`~m2l_l2m.metrics.reconstruction.ReconstructionErrors`, codes used and their perplexity;
    with a describer, its BLEU per rank on the recorded and on the reconstructed motions.

    ``data.preset`` / ``data.seed`` evaluate on another synthetic corpus (a fresh sample of the
    generator, no split of it seen in training): its motions come z-scored under its own training
    statistics and go to the tokenizer (and the describer) under theirs.
    """
    from m2l_l2m.lit.l2m_module import load_roundtrip_describer

    module = load_module(cfg.ckpt_path, "tokenizer", device)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    describer = None
    if cfg.roundtrip.m2l_ckpt:
        describer = load_roundtrip_describer(resolve_checkpoint_path(cfg.roundtrip.m2l_ckpt), device)
    size = module.model.cfg.codes
    results: dict[str, Any] = {"task": "tokenizer", "checkpoint": str(cfg.ckpt_path), "corpus": _corpus_name(dm),
                               "reconstruction": {},
                               "codebook": {"size": size}, "describer_bleu": {}, "describer_semantics": {},
                               "velocity_by_kind": {}, "judge_by_kind": {}}  # fmt: skip
    judge = _judge(dm)
    lines: list[str] = []
    for split in cfg.splits:
        _evaluate_split(module, dm, split, describer, judge, cfg.bootstrap, device, results, lines)
    results["describer"] = str(cfg.roundtrip.m2l_ckpt) if describer is not None else None
    write_outputs(out_dir, results, tokenizer_markdown(results), "codes.jsonl", lines)
    return results


def _evaluate_split(
    module: Any, dm: Any, split: str, describer: Any, judge: Any, bootstrap: Any, device: torch.device,
    results: dict[str, Any], lines: list[str],
) -> None:  # fmt: skip
    """One split of :func:`evaluate_tokenizer`: its entries added to ``results``, a JSON line of
    codes per motion to ``lines``."""
    errors = ReconstructionErrors(module.layout)
    all_codes = []
    width = describer.decoding_config.width if describer is not None else 1
    recorded_bleu, rebuilt_bleu = RankedBleu(width), RankedBleu(width)
    rank1: dict[str, list[str]] = {"recorded": [], "rebuilt": []}
    described_ids: list[str] = []
    described_refs: list[list[str]] = []
    pairs: dict[str, list] = {"recorded": [], "rebuilt": [], "ids": []}
    for batch in dm.eval_dataloader(split, "motions"):
        motion, lengths = batch.motion.to(device), batch.motion_lengths.to(device)
        tokens = module.encode(reader_input(motion, dm.layout, dm.norm, module.layout, module.norm), lengths)
        rebuilt = module.decode(tokens)[:, : motion.shape[1]]
        rebuilt[..., -1] = motion[..., -1]  # the recording's own length: compare frame by frame
        rebuilt = reader_input(rebuilt, module.layout, module.norm, dm.layout, dm.norm)
        for i, n in enumerate(lengths.tolist()):
            errors.add(motion[i, :n, :-1].cpu().numpy(), rebuilt[i, :n, :-1].cpu().numpy(), dm.norm)
            all_codes.append(tokens.codes[i, : int(tokens.counts[i])].cpu())
            pairs["recorded"].append(motion[i, :n, :-1].cpu().numpy())
            pairs["rebuilt"].append(rebuilt[i, :n, :-1].cpu().numpy())
            pairs["ids"].append(batch.motion_ids[i])
            lines.append(json.dumps({"id": batch.motion_ids[i], "split": split, "codes": all_codes[-1].tolist()}))
        if describer is not None:
            for name, frames, bleu in (("recorded", motion, recorded_bleu), ("rebuilt", rebuilt, rebuilt_bleu)):
                z = reader_input(frames, dm.layout, dm.norm, describer.layout, describer.norm)
                ranked = describer.describe(z, lengths)
                bleu.update([[d.text for d in r] for r in ranked], batch.references)
                rank1[name] += [r[0].text for r in ranked]
            described_ids += list(batch.motion_ids)
            described_refs += [list(r) for r in batch.references]
    codes = torch.cat(all_codes)
    value, used = perplexity(codes[None], torch.tensor([codes.numel()]), module.model.cfg.codes)
    results["reconstruction"][split] = errors.summary()
    results["codebook"][split] = {"used": used, "perplexity": value, "tokens": int(codes.numel())}
    truths = _truths(dm, pairs["ids"])
    if truths is not None:
        kinds = [t["kind"] for t in truths]
        results["velocity_by_kind"][split] = _velocity_by_kind(pairs["rebuilt"], pairs["recorded"], kinds)
        if judge is not None:
            results["judge_by_kind"][split] = judge_by_kind(judge, pairs["rebuilt"], pairs["recorded"], kinds)
    if describer is not None:
        ratio = _ratio_interval(rank1, described_refs, bootstrap)
        results["describer_bleu"][split] = {"recorded": recorded_bleu.compute(), "rebuilt": rebuilt_bleu.compute(),
                                            "ratio": ratio}  # fmt: skip
        semantics = _semantics(dm, described_ids, rank1)
        if semantics is not None:
            results["describer_semantics"][split] = semantics


def _corpus_name(dm: Any) -> str:
    """What corpus the evaluation read: ``synthetic small seed 0``, or the release's path."""
    return f"synthetic {dm.preset} seed {dm.seed}" if dm.source == "synthetic" else f"{dm.source} {dm.path}"


def _ratio_interval(rank1: dict[str, list[str]], references: list[list[str]], bootstrap: DictConfig) -> Any:
    """Rank-1 BLEU of the reconstructions over that of the recordings, with its paired bootstrap
    interval over the split's motions (``{"value", "low", "high", "level"}``; None where the
    recordings' BLEU is 0): how far a split of a hundred motions can tell two tokenizers apart."""
    if float(bleu_from_statistics(bleu_statistics(rank1["recorded"], references).sum(axis=0))) == 0:
        return None
    interval = paired_ratio_interval(rank1["rebuilt"], rank1["recorded"], references, resamples=bootstrap.resamples,
                                     level=bootstrap.level, seed=bootstrap.seed)  # fmt: skip
    return {**interval.as_dict(), "level": bootstrap.level}


def _truths(dm: Any, motion_ids: list[str]) -> list[dict[str, Any]] | None:
    """The synthetic corpus's truths (kind, side, direction, ...) of each motion; None on a corpus
    without them."""
    position = {m: i for i, m in enumerate(dm.corpus.motion_ids)}
    truths = [dm.corpus.meta[position[m]].get("synthetic") for m in motion_ids]
    return None if not truths or any(t is None for t in truths) else truths


def _judge(dm: Any) -> Any:
    """The independent kind judge of ``m2l-eval`` on language to motion (fit on the training
    split's recordings), or None on a corpus without kinds."""
    from m2l_l2m.evaluation.kind_judging import synthetic_kinds, train_kind_judge

    if not synthetic_kinds(dm.corpus, dm.corpus.splits["train"]):
        return None
    return train_kind_judge(dm)


def judge_by_kind(judge: Any, rebuilt: list, recorded: list, kinds: list[str]) -> dict[str, Any]:
    """How often the independent judge names the kind of the reconstructions and of the recordings
    ([T, F] each): ``{"rebuilt", "recorded": shares, "per_kind": {kind: rebuilt share}, "taken_for":
    {kind: the kind most often named instead, None where none}}``. The reconstructions' share is the
    ceiling of the judge target for a token model with these codes."""
    rebuilt_kinds, recorded_kinds = judge.predict(rebuilt), judge.predict(recorded)
    per_kind, taken_for = {}, {}
    for kind in sorted(set(kinds)):
        named = [p for p, k in zip(rebuilt_kinds, kinds) if k == kind]
        per_kind[kind] = sum(p == kind for p in named) / len(named)
        wrong = [p for p in named if p != kind]
        taken_for[kind] = max(sorted(set(wrong)), key=wrong.count) if wrong else None
    share = lambda names: sum(p == k for p, k in zip(names, kinds)) / len(kinds)  # noqa: E731
    return {"rebuilt": share(rebuilt_kinds), "recorded": share(recorded_kinds), "per_kind": per_kind,
            "taken_for": taken_for}  # fmt: skip


def _velocity_by_kind(rebuilt: list, recorded: list, kinds: list[str]) -> dict[str, Any]:
    """Per kind the reconstructions' mean |velocity| over the recordings' (on the kind's moving
    joints, :func:`~m2l_l2m.metrics.motion_stats.compare_by_kind`), and the share of kinds within
    25 %: the ceiling of what a token model can reach on the velocity target with these codes."""
    by_kind = compare_by_kind(rebuilt, kinds, recorded, kinds)
    ratios = {k: v["ratio"]["mean_abs_velocity"] for k, v in sorted(by_kind.items()) if k != "all"}
    return {"ratio": ratios, "within_25pct": by_kind["all"]["kinds_within_25pct"]["mean_abs_velocity"]}


def _semantics(dm: Any, motion_ids: list[str], rank1: dict[str, list[str]]) -> dict[str, Any] | None:
    """On the synthetic corpus: what the describer's rank-1 descriptions of the recorded and of the
    reconstructed motions ``motion_ids`` name right (kind, side, direction, ...): where the
    tokenizer loses what."""
    truths = _truths(dm, motion_ids)
    if truths is None:
        return None
    from m2l_l2m.data.synthetic import semantic_accuracy

    return {name: semantic_accuracy(texts, truths) for name, texts in rank1.items()}
