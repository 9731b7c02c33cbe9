"""``m2l-eval`` on a tokenizer checkpoint: how well each split's motions come back from their tokens,
codebook use, and (with ``roundtrip.m2l_ckpt``) what a describer makes of the reconstructions."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.metrics.reconstruction import ReconstructionErrors
from m2l_l2m.models.tokenizer import perplexity


def evaluate_tokenizer(cfg: DictConfig, out_dir: Path, device: torch.device, datamodule_for) -> dict[str, Any]:  # noqa: ANN001
    """Reconstruction per split (each motion once, at the evaluation offset): the errors of
    :class:`~m2l_l2m.metrics.reconstruction.ReconstructionErrors`, codes used and their perplexity;
    with a describer, its BLEU per rank on the recorded and on the reconstructed motions."""
    from m2l_l2m.cli.evaluate import write_outputs
    from m2l_l2m.lit.l2m_module import judge_input, load_roundtrip_describer

    module = load_module(cfg.ckpt_path, "tokenizer", device)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    describer = None
    if cfg.roundtrip.m2l_ckpt:
        describer = load_roundtrip_describer(resolve_checkpoint_path(cfg.roundtrip.m2l_ckpt), device)
    size = module.model.cfg.codes
    results: dict[str, Any] = {"task": "tokenizer", "checkpoint": str(cfg.ckpt_path), "reconstruction": {},
                               "codebook": {"size": size}, "describer_bleu": {}, "describer_semantics": {}}  # fmt: skip
    lines = []
    for split in cfg.splits:
        errors = ReconstructionErrors(module.layout)
        all_codes = []
        width = describer.decoding["width"] if describer is not None else 1
        recorded_bleu, rebuilt_bleu = RankedBleu(width), RankedBleu(width)
        rank1: dict[str, list[str]] = {"recorded": [], "rebuilt": []}
        described_ids: list[str] = []
        for batch in dm.eval_dataloader(split, "motions"):
            motion, lengths = batch.motion.to(device), batch.motion_lengths.to(device)
            tokens = module.encode(motion, lengths)
            rebuilt = module.decode(tokens)[:, : motion.shape[1]]
            rebuilt[..., -1] = motion[..., -1]  # the recording's own length: compare frame by frame
            for i, n in enumerate(lengths.tolist()):
                errors.add(motion[i, :n, :-1].cpu().numpy(), rebuilt[i, :n, :-1].cpu().numpy(), module.norm)
                all_codes.append(tokens.codes[i, : int(tokens.counts[i])].cpu())
                lines.append(json.dumps({"id": batch.motion_ids[i], "split": split, "codes": all_codes[-1].tolist()}))
            if describer is not None:
                for name, frames, bleu in (("recorded", motion, recorded_bleu), ("rebuilt", rebuilt, rebuilt_bleu)):
                    z = judge_input(frames, module.layout, module.norm, describer.layout, describer.norm)
                    ranked = describer.describe(z, lengths)
                    bleu.update([[d.text for d in r] for r in ranked], batch.references)
                    rank1[name] += [r[0].text for r in ranked]
                described_ids += list(batch.motion_ids)
        codes = torch.cat(all_codes)
        value, used = perplexity(codes[None], torch.tensor([codes.numel()]), size)
        results["reconstruction"][split] = errors.summary()
        results["codebook"][split] = {"used": used, "perplexity": value, "tokens": int(codes.numel())}
        if describer is not None:
            results["describer_bleu"][split] = {"recorded": recorded_bleu.compute(), "rebuilt": rebuilt_bleu.compute()}
            semantics = _semantics(dm, described_ids, rank1)
            if semantics is not None:
                results["describer_semantics"][split] = semantics
    results["describer"] = str(cfg.roundtrip.m2l_ckpt) if describer is not None else None
    write_outputs(out_dir, results, tokenizer_markdown(results), "codes.jsonl", lines)
    return results


def _semantics(dm: Any, motion_ids: list[str], rank1: dict[str, list[str]]) -> dict[str, Any] | None:
    """On the synthetic corpus: what the describer's rank-1 descriptions of the recorded and of the
    reconstructed motions ``motion_ids`` name right (kind, side, direction, ...): where the
    tokenizer loses what."""
    corpus = dm.corpus
    position = {m: i for i, m in enumerate(corpus.motion_ids)}
    truths = [corpus.meta[position[m]].get("synthetic") for m in motion_ids]
    if not truths or any(t is None for t in truths):
        return None
    from m2l_l2m.data.synthetic import semantic_accuracy

    return {name: semantic_accuracy(texts, truths) for name, texts in rank1.items()}


def tokenizer_markdown(results: dict[str, Any]) -> str:
    """The reconstruction table (one row per split), codebook use, and the describer's BLEU."""
    splits = list(results["reconstruction"])
    groups = sorted({g for s in splits for g in results["reconstruction"][s]["rmse_degrees"]})
    out = ["# Motion tokenizer: reconstruction", ""]
    head = "| split | RMSE (z) | " + " | ".join(f"RMSE {g} (deg)" for g in groups)
    out += [head + " | points (mm) | root path (mm) | root at the end (mm) |", "|---|" + "---:|" * (len(groups) + 4)]
    fmt = lambda v: "-" if v is None else f"{v:.1f}"  # noqa: E731
    for s in splits:
        r = results["reconstruction"][s]
        degrees = " | ".join(f"{r['rmse_degrees'][g]:.2f}" for g in groups)
        out.append(f"| {s.capitalize()} | {r['rmse_z']:.3f} | {degrees} | {r['position_error_mm']:.1f} | "
                   f"{fmt(r['root_path_error_mm'])} | {fmt(r['root_end_error_mm'])} |")  # fmt: skip
    out += ["", "Points: the mean distance of the stick figure's points, the pose alone (root at the origin); "
            "root path: the mean distance of the integrated root trajectories.", ""]  # fmt: skip
    out += ["## Codebook", "", f"| split | codes used (of {results['codebook']['size']}) | perplexity | tokens |",
            "|---|---:|---:|---:|"]  # fmt: skip
    for s in splits:
        c = results["codebook"][s]
        out.append(f"| {s.capitalize()} | {c['used']} | {c['perplexity']:.1f} | {c['tokens']} |")
    if results["describer_bleu"]:
        out += ["", f"## The describer on recorded and reconstructed motions (BLEU-4 rank 1; {results['describer']})",
                "", "| split | recorded | reconstructed | ratio |", "|---|---:|---:|---:|"]  # fmt: skip
        for s, b in results["describer_bleu"].items():
            a, r = b["recorded"][0], b["rebuilt"][0]
            out.append(f"| {s.capitalize()} | {a:.4f} | {r:.4f} | {r / a if a else float('nan'):.3f} |")
    if results.get("describer_semantics"):
        out += ["", "## What the describer names right, recorded against reconstructed (rank 1)", "",
                "| split | motions | kind | side (named) | direction (named) | count (named) |",
                "|---|---|---:|---:|---:|---:|"]  # fmt: skip
        pct = lambda v: "-" if v is None else f"{100 * v:.1f} %"  # noqa: E731
        for s, pair in results["describer_semantics"].items():
            for name, a in pair.items():
                cells = [f"{pct(a[k])} ({a[k + '_named']})" for k in ("side", "direction", "count")]
                out.append(f"| {s.capitalize()} | {name} | {pct(a['kind'])} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"
