"""``m2l-eval``: decode splits with a checkpoint; BLEU per rank (paper table 2), baselines, semantics."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from m2l_l2m.analysis.generation import recorded_motions, synthetic_kinds, train_kind_judge
from m2l_l2m.analysis.motion_stats import CycleCounter, compare_by_kind, count_fidelity
from m2l_l2m.checkpoints import CheckpointError, load_module, read_checkpoint_info, resolve_checkpoint_path
from m2l_l2m.cli.evaluate_protocol import (
    ProtocolCollector,
    is_published,
    load_evaluator,
    multimodality_groups,
    protocol_markdown,
    recorded_embeddings,
    write_protocol,
)
from m2l_l2m.cli.hydra_app import config_dir, require_values, write_json
from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.motion import downsample
from m2l_l2m.decoding.generate import ranked_joints
from m2l_l2m.metrics.baselines import most_frequent_sentence, nearest_neighbour_descriptions
from m2l_l2m.metrics.bleu import RankedBleu, corpus_bleu
from m2l_l2m.metrics.bleu_intervals import (
    bleu_interval,
    check_bootstrap,
    paired_ratio_interval,
    reference_agreement,
)
from m2l_l2m.metrics.captions import caption_metrics
from m2l_l2m.metrics.kind_judge import kind_fidelity, rank_spread

log = logging.getLogger("m2l_l2m.eval")
RANK_NAMES = ("1st", "2nd", "3rd", "4th", "5th", "6th", "7th", "8th", "9th", "10th")


def _device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def load_m2l(path: str | Path, device: torch.device):  # noqa: ANN201 - M2LModule, imported lazily
    return load_module(path, "m2l", device)


def datamodule_for(data_config: dict[str, Any], overrides: dict[str, Any], batch_size: int) -> MotionLanguageDataModule:
    """The checkpoint's data config with the non-null overrides applied, set up."""
    config = {**data_config, **{k: v for k, v in overrides.items() if v is not None}, "eval_batch_size": batch_size}
    dm = MotionLanguageDataModule(**config)
    dm.prepare_data()
    dm.setup()
    return dm


def check_vocabulary(checkpoint_words: list[str], data_words: list[str], path: str) -> None:
    if checkpoint_words == data_words:
        return
    first = next((i for i, (a, b) in enumerate(zip(checkpoint_words, data_words)) if a != b), None)
    where = f"first difference at id {first}: {checkpoint_words[first]!r} vs {data_words[first]!r}" if first else ""
    raise CheckpointError(
        f"the data's vocabulary ({len(data_words)} words) does not match checkpoint {path} "
        f"({len(checkpoint_words)} words){'; ' + where if where else ''}: "
        "evaluate with the data config it was trained on"
    )


def evaluate_m2l(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    try:  # before the decoding, not after it
        check_bootstrap(cfg.bootstrap.level, cfg.bootstrap.resamples)
    except ValueError as error:
        raise ValueError(f"bootstrap: {error}") from None
    device = _device(cfg.device)
    module = load_m2l(cfg.ckpt_path, device)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    check_vocabulary(state["vocab"], dm.vocab.words, cfg.ckpt_path)
    decoding = {k: v for k, v in OmegaConf.to_container(cfg.decoding).items() if v is not None}
    width = decoding.get("width", module.decoding["width"])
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
        bleu = RankedBleu(width)
        ids, refs, rank1 = [], [], []
        loader = dm.eval_dataloader(split, "motions")
        for batch in _progress(loader, f"{split}: describing"):
            ranked = module.describe(batch.motion.to(device), batch.motion_lengths.to(device), **decoding)
            bleu.update([[d.text for d in r] for r in ranked], batch.references)
            for motion_id, references, r in zip(batch.motion_ids, batch.references, ranked):
                ids.append(motion_id)
                refs.append(references)
                rank1.append(r[0].text)
                hypotheses = [{"text": d.text, "log_prob": d.log_prob} for d in r]
                line = {"id": motion_id, "split": split, "references": references, "hypotheses": hypotheses}
                lines.append(json.dumps(line))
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
            from m2l_l2m.data.synthetic import ATTRIBUTES, confusion, semantic_accuracy

            semantic[split] = semantic_accuracy(rank1, truths)
            confusions[split] = {key: confusion(rank1, truths, key) for key in ATTRIBUTES}
    results["baselines"]["most_frequent_sentence_text"] = constant
    results["semantic_accuracy"] = semantic
    results["confusion"] = confusions
    write_outputs(out_dir, results, results_markdown(results, width), "hypotheses.jsonl", lines)
    return results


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


def uncertainty_markdown(uncertainty: dict[str, dict[str, Any]]) -> list[str]:
    """The bootstrap intervals and the reference agreement, one row per split."""
    rows = {split: u for split, u in uncertainty.items() if u}
    if not rows:
        return []
    first = next(iter(rows.values()))
    level, resamples = 100 * first["level"], first["resamples"]
    out = [
        f"## How sure: rank 1 ({level:g} % percentile bootstrap over the split's motions, {resamples} resamples)",
        "",
        "| split | BLEU-4 rank 1 | interval | x nearest neighbour | interval | references' agreement | "
        "rank 1 on the same references | rows |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for split, u in rows.items():
        b, r, a = u["bleu_rank1"], u["vs_nearest_neighbour"], u["reference_agreement"]
        ratio = f"{r['value']:.2f}x | {r['low']:.2f}-{r['high']:.2f}x" if r else "n/a | n/a"
        out.append(
            f"| {split.capitalize()} | {b['value']:.4f} | {b['low']:.4f}-{b['high']:.4f} | {ratio} | "
            f"{a['references']:.4f} | {a['hypotheses']:.4f} | {a['rows']} |"
        )
    out += [
        "",
        "References' agreement: each reference of a motion with two or more, scored (corpus BLEU-4) against that "
        "motion's other references: how well the annotators describe like each other. The next column scores "
        "the rank-1 description against exactly the same reference sets.",
        "",
    ]
    return out


def write_outputs(out_dir: Path, results: dict[str, Any], markdown: str, listing: str, lines: list[str]) -> None:
    """results.json, results.md and the per-item listing (one JSON object a line)."""
    (out_dir / listing).write_text("\n".join(lines) + "\n")
    write_json(out_dir / "results.json", results)
    (out_dir / "results.md").write_text(markdown)


def rank_table(table: dict[str, list[float]], width: int, percent: bool = False) -> list[str]:
    """Markdown rows of a per-rank table: one row per split, columns 1st..Wth."""
    fmt = (lambda v: f"{100 * v:.1f}%") if percent else (lambda v: f"{v:.4f}")  # noqa: E731
    header = ["| split | " + " | ".join(RANK_NAMES[:width]) + " |", "|---|" + "---:|" * width]
    return header + [f"| {s.capitalize()} | " + " | ".join(fmt(v) for v in vals) + " |" for s, vals in table.items()]


def captions_markdown(model: dict[str, dict[str, float]], neighbour: dict[str, dict[str, float]]) -> list[str]:
    """The caption metrics in the layout of TM2T's table (x 100, as the papers print them)."""
    if not model:
        return []
    out = ["## Caption metrics of the rank-1 description (x 100, the TM2T table's layout)", "",
           "| split | model | BLEU@1 | BLEU@4 | ROUGE-L | CIDEr |", "|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for split, row in model.items():
        for name, values in (("this model", row), ("nearest neighbour", neighbour.get(split))):
            if values:
                cells = " | ".join(f"{100 * values[k]:.1f}" for k in ("bleu1", "bleu4", "rouge_l", "cider"))
                out.append(f"| {split.capitalize()} | {name} | {cells} |")
    out += ["", "BLEU@1 and BLEU@4: corpus BLEU (torchmetrics); ROUGE-L: F-measure against the best reference "
            "(torchmetrics); CIDEr: CIDEr-D as coco-caption computes it (`m2l_l2m.metrics.captions`), document "
            "frequencies over the split's references.", ""]  # fmt: skip
    return out


def results_markdown(results: dict[str, Any], width: int) -> str:
    """The paper's table 2 layout (rows Train/Test, columns 1st..5th), then baselines and semantics."""
    out = ["# Motion to language: corpus BLEU-4 per hypothesis rank", "", *rank_table(results["bleu"], width), ""]
    out += ["## Baselines (BLEU-4)", "", "| split | most frequent sentence | nearest neighbour |", "|---|---:|---:|"]
    for split, b in results["baselines"].items():
        if isinstance(b, dict):
            out.append(f"| {split.capitalize()} | {b['most_frequent_sentence']:.4f} | {b['nearest_neighbour']:.4f} |")
    out += ["", f'Most frequent training sentence: "{results["baselines"].get("most_frequent_sentence_text", "")}".']
    out += ["Nearest neighbour: the first annotation of the training motion with the closest per-joint mean and "
            "standard deviation (leave-one-out on the training split).", ""]  # fmt: skip
    out += uncertainty_markdown(results.get("uncertainty") or {})
    out += captions_markdown(results.get("captions") or {}, results.get("captions_nearest_neighbour") or {})
    if results.get("semantic_accuracy"):
        out += semantic_table(
            results["semantic_accuracy"],
            "Semantic accuracy of the rank-1 description (synthetic corpus)",
            "kind: share of all motions; others: share right where the description names it (count named).",
        )
    for split, tables in (results.get("confusion") or {}).items():
        if split != "train":
            out += confusion_markdown(tables, split)
    return "\n".join(out)


def confusion_markdown(tables: dict[str, dict[str, dict[str, int]]], split: str) -> list[str]:
    """Markdown lines: per attribute, rows the true value, columns what the rank-1 description names
    (``(none)``: names no value), the diagonal in bold, and each row's share named correctly."""
    out = [f"## What the rank-1 descriptions name ({split}), against the truth", ""]
    for key, table in tables.items():
        if not table:
            continue
        columns = sorted({c for row in table.values() for c in row} - {"(none)"}) + ["(none)"]
        header = "| true \\ named | " + " | ".join(columns) + " | correct |"
        out += [f"**{key}** (rows: true; columns: named)", "", header, "|---|" + "---:|" * (len(columns) + 1)]
        for truth, row in table.items():
            cells = [f"**{row.get(c, 0)}**" if c == truth else str(row.get(c, 0) or "") for c in columns]
            right = row.get(truth, 0) / max(1, sum(row.values()))
            out.append(f"| {truth} | " + " | ".join(cells) + f" | {100 * right:.0f}% |")
        out.append("")
    return out


def semantic_table(accuracy: dict[str, dict[str, Any]], title: str, note: str) -> list[str]:
    """Markdown lines: per split the kind accuracy, and per named attribute its accuracy (count named)."""
    out = [f"## {title}", "", "| split | kind | side | direction | speed | count |", "|---|---:|---:|---:|---:|---:|"]
    for split, s in accuracy.items():
        named = [f"{_pct(s[k])} ({s[k + '_named']})" for k in ("side", "direction", "speed", "count")]
        out.append(f"| {split.capitalize()} | " + " | ".join([_pct(s["kind"]), *named]) + " |")
    return [*out, "", note, ""]


def _pct(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f}%"


def _progress(iterable, description: str):  # noqa: ANN001, ANN202
    from rich.progress import track

    return track(iterable, description=description, transient=True, disable=not sys.stderr.isatty())


def evaluate_l2m(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """Round trip (paper tables 3 and 4): generate W motions per sentence, describe each with a
    frozen motion-to-language checkpoint, corpus BLEU per rank against the source motion's references."""
    from m2l_l2m.data.synthetic import attributes, semantic_accuracy
    from m2l_l2m.lit.l2m_module import check_judge, judge_input, load_roundtrip_describer

    if not cfg.roundtrip.m2l_ckpt:
        raise CheckpointError("evaluating a language-to-motion checkpoint needs roundtrip.m2l_ckpt=<an m2l checkpoint>")
    device = _device(cfg.device)
    describer = load_roundtrip_describer(resolve_checkpoint_path(cfg.roundtrip.m2l_ckpt), device)
    module = load_module(cfg.ckpt_path, "l2m", device)
    check_judge(module.layout, describer.layout)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    check_vocabulary(state["vocab"], dm.vocab.words, cfg.ckpt_path)
    module.configure_generation(**OmegaConf.to_container(cfg.generation))
    width = module.generation["width"]
    corpus = dm.corpus
    position = {motion_id: k for k, motion_id in enumerate(corpus.motion_ids)}
    results: dict[str, Any] = {"task": "l2m", "model": module.task, "checkpoint": str(cfg.ckpt_path)}
    results.update(m2l_checkpoint=str(cfg.roundtrip.m2l_ckpt), roundtrip_bleu={}, m2l_bleu={}, relative={})
    semantic: dict[str, Any] = {}
    judge = train_kind_judge(dm) if synthetic_kinds(corpus, corpus.splits["train"]) else None
    counter = None
    if judge is not None:  # the repetition counter, fit on the recorded training motions
        train_motions, train_kinds = recorded_motions(dm, "train")
        counter = CycleCounter().fit(train_motions, train_kinds, synthetic_counts(corpus, "train"))
    # with a root block, also a judge of the joint angles alone: comparable with a model without one
    n_joints = len(module.layout.joints)
    joint_judge = train_kind_judge(dm, n_joints) if judge is not None and module.layout.has_root else None
    results.update(kind_fidelity={}, generated_vs_recorded={}, rank_spread={}, count_fidelity={})
    if joint_judge is not None:
        results["kind_fidelity_joints"] = {}
    collector = protocol_collector(cfg, module, device, dm)
    lines = []
    for split in cfg.splits:
        bleu, m2l_bleu = RankedBleu(width), RankedBleu(describer.decoding["width"])
        seen, descriptions, truths, generated, kinds, named_counts = 0, [], [], [], [], []
        for batch in _progress(dm.eval_dataloader(split, "annotations"), f"{split}: round trip"):
            if cfg.max_sentences is not None and seen >= cfg.max_sentences:
                break
            seen += len(batch)
            words, lengths = batch.words.to(device), batch.word_lengths.to(device)
            result, ranked = module.generate_and_describe(words, lengths, describer=describer)
            if collector is not None and split == cfg.protocol.split:
                collector.add(batch, result)
            bleu.update([[d.text for d in r] for r in ranked], batch.references)
            generated += ranked_joints(result)
            for motion_id, text, refs, r in zip(batch.motion_ids, batch.texts, batch.references, ranked):
                descriptions.append(r[0].text)
                truth = corpus.meta[position[motion_id]].get("synthetic")
                if truth is not None:
                    kinds.append(truth["kind"])
                    named = attributes(text)
                    named_counts.append(named["count"])
                    truths.append({k: named[k] if named[k] is not None else truth.get(k) for k in named})
                described = [{"text": d.text, "log_prob": d.log_prob} for d in r]
                lines.append(json.dumps({"id": motion_id, "split": split, "sentence": text, "references": refs,
                                         "roundtrip": described}))  # fmt: skip
        if judge is not None and len(kinds) == len(generated):
            results["kind_fidelity"][split] = kind_fidelity(judge, generated, kinds)
            if joint_judge is not None:
                only_joints = [[m[:, :n_joints] for m in motions] for motions in generated]
                results["kind_fidelity_joints"][split] = kind_fidelity(joint_judge, only_joints, kinds)
            recorded, recorded_kinds = recorded_motions(dm, split)
            rank1 = [motions[0] for motions in generated]
            results["generated_vs_recorded"][split] = compare_by_kind(rank1, kinds, recorded, recorded_kinds)
            results["rank_spread"][split] = rank_spread(generated, kinds, recorded, recorded_kinds)
            recorded_counts = synthetic_counts(corpus, split)
            results["count_fidelity"][split] = count_fidelity(counter, rank1, named_counts, kinds, recorded,
                                                              recorded_kinds, recorded_counts)  # fmt: skip
        for batch in dm.eval_dataloader(split, "motions"):
            motion = judge_input(batch.motion, module.layout, module.norm, describer.layout, describer.norm)
            ranked = describer.describe(motion.to(device), batch.motion_lengths.to(device))
            m2l_bleu.update([[d.text for d in r] for r in ranked], batch.references)
        results["roundtrip_bleu"][split] = bleu.compute()
        results["m2l_bleu"][split] = m2l_bleu.compute()
        best = max(results["m2l_bleu"][split])
        results["relative"][split] = [v / best if best > 0 else 0.0 for v in results["roundtrip_bleu"][split]]
        if truths and len(truths) == len(descriptions):
            semantic[split] = semantic_accuracy(descriptions, truths)
    results["semantic_accuracy"] = semantic
    markdown = roundtrip_markdown(results, width)
    if collector is not None:
        protocol = run_protocol(cfg, collector, module, dm, results["model"])
        write_protocol(out_dir, protocol)
        results["protocol"] = protocol
        markdown += "\n\n" + "\n".join(protocol_markdown(protocol))
    write_outputs(out_dir, results, markdown, "roundtrip.jsonl", lines)
    return results


def protocol_collector(cfg: DictConfig, module: Any, device: torch.device, dm: Any = None) -> ProtocolCollector | None:
    """The protocol's collector when ``protocol.evaluator`` is set (its split checked first)."""
    if not cfg.protocol.evaluator:
        return None
    if cfg.protocol.split not in cfg.splits:
        raise ValueError(f"protocol.split={cfg.protocol.split} is not among splits={list(cfg.splits)}")
    judge = load_evaluator(cfg.protocol.evaluator, device, cfg.protocol.get("word_vectors"), dm)
    return ProtocolCollector(judge, module.layout, module.norm, device)


def run_protocol(cfg: DictConfig, collector: ProtocolCollector, module: Any, dm: Any, name: str) -> dict[str, Any]:
    """The protocol's rows from what the round trip collected, MultiModality's generations, and
    the recorded training motions for the Real row's FID."""
    p = cfg.protocol
    groups = multimodality_groups(collector, module, dm, p.split, p.mm_sentences, p.mm_generations)
    reference = recorded_embeddings(collector, dm, "train")
    protocol = collector.rows(name, reference, groups, p.repeats)
    protocol.update(split=p.split, evaluator=str(p.evaluator), published=is_published(collector.evaluator))
    return protocol


def synthetic_counts(corpus, split: str) -> list[int | None]:  # noqa: ANN001 - PreparedCorpus
    """The true repetition count of each motion of a split (synthetic data; None where it has none)."""
    return [(corpus.meta[i].get("synthetic") or {}).get("count") for i in corpus.splits[split]]


def fidelity_markdown(results: dict[str, Any]) -> list[str]:
    """The independent kind judge, and generated vs recorded duration and speed per kind."""
    if not results.get("kind_fidelity"):
        return []
    out = ["## Kind fidelity (independent judge: a random forest on recorded training motions)", "",
           "| split | rank 1 | any of W | all W | sentences | most often predicted (rank 1) |",
           "|---|---:|---:|---:|---:|---|"]  # fmt: skip
    for key, label in (("kind_fidelity", ""), ("kind_fidelity_joints", ", joint angles only")):
        for split, f in results.get(key, {}).items():
            common = ", ".join(f"{k} {v}" for k, v in list(f["predicted"].items())[:3])
            out.append(f"| {split.capitalize()}{label} | {_pct(f['rank1'])} | {_pct(f['any'])} | "
                       f"{_pct(f.get('all'))} | {f['n']} | {common} |")  # fmt: skip
    out.append("")
    for split, spread in results.get("rank_spread", {}).items():
        out.append(
            f"How much the W ranks of a sentence differ ({split}, the judge's features): "
            f"{spread['ranks']:.2f} against {spread['recorded']:.2f} between two recordings of one kind "
            f"(ratio {spread['ratio']:.2f})."
        )
    for split, c in results.get("count_fidelity", {}).items():
        out.append(
            f"Repetitions ({split}): the rank-1 motion repeats as often as its sentence says for "
            f"{_pct(c['generated'])} of {c['n']} sentences that name a count (the cycle counter reads "
            f"{_pct(c['recorded'])} of {c['n_recorded']} recorded motions right)."
        )
    out.append("")
    for split, table in results.get("generated_vs_recorded", {}).items():
        out += [f"### Rank-1 generated vs recorded motions per kind ({split}; ratio generated / recorded)", "",
                "| kind | n | duration | temporal std | mean abs velocity | dominant frequency |",
                "|---|---:|---:|---:|---:|---:|"]  # fmt: skip
        for kind, row in table.items():
            if kind == "all":
                continue
            r = row["ratio"]
            out.append(f"| {kind} | {row['n_generated']} | {r['duration']:.2f} | {r['temporal_std']:.2f} | "
                       f"{r['mean_abs_velocity']:.2f} | {r['dominant_frequency']:.2f} |")  # fmt: skip
        if "all" in table:
            w = table["all"]["kinds_within_25pct"]
            out += ["", f"Kinds within 25 % of the recorded motions: duration {_pct(w['duration'])}, "
                        f"mean abs velocity {_pct(w['mean_abs_velocity'])}."]  # fmt: skip
        out.append("")
    return out


def roundtrip_markdown(results: dict[str, Any], width: int) -> str:
    """Tables 3 (round-trip BLEU per rank) and 4 (relative to the best motion-to-language BLEU)."""
    m2l = "; ".join(f"{s}: " + ", ".join(f"{v:.4f}" for v in vals) for s, vals in results["m2l_bleu"].items())
    out = ["# Language to motion: round-trip corpus BLEU-4 per motion rank (table 3)", "",
           *rank_table(results["roundtrip_bleu"], width), "",
           "## Relative to the best motion-to-language BLEU (table 4)", "",
           *rank_table(results["relative"], width, percent=True), "",
           f"Motion to language on the real motions, per rank: {m2l}", ""]  # fmt: skip
    if results.get("semantic_accuracy"):
        out += semantic_table(
            results["semantic_accuracy"],
            "Semantic accuracy of the round trip (synthetic corpus)",
            "Does the description of the rank-1 generated motion name what the input sentence names "
            "(parameters the sentence leaves out: the motion's true ones)?",
        )
    out += fidelity_markdown(results)
    return "\n".join(out)


@hydra.main(version_base="1.3", config_path=config_dir(), config_name="eval")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        require_values(cfg)
        cfg.ckpt_path = str(resolve_checkpoint_path(cfg.ckpt_path))
        log.info("checkpoint: %s", cfg.ckpt_path)
        info = read_checkpoint_info(cfg.ckpt_path)
        if info.get("task") == "m2l":
            results = evaluate_m2l(cfg, out_dir)
        elif info.get("task") in ("l2m", "l2m_tokens"):
            results = evaluate_l2m(cfg, out_dir)
        elif info.get("task") == "tokenizer":
            from m2l_l2m.cli.evaluate_tokenizer import evaluate_tokenizer

            results = evaluate_tokenizer(cfg, out_dir, _device(cfg.device), datamodule_for)
        elif info.get("task") == "evaluator":
            from m2l_l2m.cli.evaluate_protocol import evaluate_evaluator

            results = evaluate_evaluator(cfg, out_dir, _device(cfg.device), datamodule_for)
        else:
            raise CheckpointError(f"{cfg.ckpt_path}: unknown task {info.get('task')!r}")
    except (CheckpointError, FileNotFoundError, ValueError) as err:
        sys.exit(f"m2l-eval: error: {err}")
    print((out_dir / "results.md").read_text())
    listing = {"m2l": "hypotheses.jsonl", "tokenizer": "codes.jsonl", "evaluator": "evaluator.jsonl"}.get(
        results["task"], "roundtrip.jsonl"
    )
    print(f"results: {out_dir / 'results.json'} (and results.md, {listing})")


if __name__ == "__main__":
    main()
