"""Language to motion evaluated: the round trip (paper tables 3 and 4), semantics, the judge, the
motions' statistics, the protocol."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from m2l_l2m.checkpoints import CheckpointError, resolve_checkpoint_path
from m2l_l2m.decoding.generate import ranked_joints
from m2l_l2m.errors import ConfigError
from m2l_l2m.evaluation.common import check_vocabulary, datamodule_for, device_for, progress_over, write_outputs
from m2l_l2m.evaluation.count_reading import read_count
from m2l_l2m.evaluation.kind_judging import (
    is_one_action,
    recorded_motions,
    synthetic_kinds,
    train_kind_judge,
    train_step_reader,
)
from m2l_l2m.evaluation.protocol import (
    ProtocolCollector,
    is_published,
    load_evaluator,
    multimodality_groups,
    recorded_embeddings,
    write_protocol,
)
from m2l_l2m.evaluation.reports import protocol_markdown, roundtrip_markdown
from m2l_l2m.evaluation.step_generation import StepSentence, has_steps, step_generation_figures, step_sentence
from m2l_l2m.lit.l2m_module import reader_input
from m2l_l2m.lit.loading import load_module
from m2l_l2m.metrics.bleu import RankedBleu
from m2l_l2m.metrics.kind_judge import kind_fidelity, rank_spread
from m2l_l2m.metrics.motion_stats import CycleCounter, compare_by_kind, count_fidelity


def evaluate_l2m(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """Round trip (paper tables 3 and 4): generate W motions per sentence, describe each with a
    frozen motion-to-language checkpoint, corpus BLEU per rank against the source motion's
    references; on the synthetic corpus also what the descriptions name, the independent judge and
    the motions' statistics; with ``protocol.evaluator`` the field's protocol."""
    from m2l_l2m.lit.l2m_module import check_readable, load_roundtrip_describer

    if not cfg.roundtrip.m2l_ckpt:
        raise CheckpointError("evaluating a language-to-motion checkpoint needs roundtrip.m2l_ckpt=<an m2l checkpoint>")
    device = device_for(cfg.device)
    describer = load_roundtrip_describer(resolve_checkpoint_path(cfg.roundtrip.m2l_ckpt), device)
    module = load_module(cfg.ckpt_path, "l2m", device)
    check_readable(module.layout, describer.layout)
    state = module.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    check_vocabulary(state["vocab"], dm.vocab.words, cfg.ckpt_path)
    module.configure_generation(**OmegaConf.to_container(cfg.generation))
    if hasattr(module, "adopt_clause_openers"):
        module.adopt_clause_openers(dm.checkpoint_state())
    results: dict[str, Any] = {"task": "l2m", "model": module.task, "checkpoint": str(cfg.ckpt_path)}
    results.update(m2l_checkpoint=str(cfg.roundtrip.m2l_ckpt), roundtrip_bleu={}, m2l_bleu={}, relative={})
    judges = Judges.fit(dm, module.layout)
    results.update(kind_fidelity={}, generated_vs_recorded={}, rank_spread={}, count_fidelity={})
    if judges.joints is not None:
        results["kind_fidelity_joints"] = {}
    collector = protocol_collector(cfg, module, device, dm)
    semantic: dict[str, Any] = {}
    lines: list[str] = []
    for split in cfg.splits:
        trip = _round_trip(
            cfg, module, describer, dm, split, device, collector if split == cfg.protocol.split else None
        )
        lines += trip.lines
        _synthetic_figures(results, semantic, judges, dm, split, trip)
        results["roundtrip_bleu"][split] = trip.bleu.compute()
        results["m2l_bleu"][split] = _describer_bleu(module, describer, dm, split, device)
        best = max(results["m2l_bleu"][split])
        results["relative"][split] = [v / best if best > 0 else 0.0 for v in results["roundtrip_bleu"][split]]
    results["semantic_accuracy"] = semantic
    markdown = roundtrip_markdown(results, module.generation_config.width)
    if collector is not None:
        protocol = run_protocol(cfg, collector, module, dm, results["model"])
        write_protocol(out_dir, protocol)
        results["protocol"] = protocol
        markdown += "\n\n" + "\n".join(protocol_markdown(protocol))
    write_outputs(out_dir, results, markdown, "roundtrip.jsonl", lines)
    return results


@dataclass
class RoundTrip:
    """One split's round trip: per sentence its W generated motions' joints (``generated``), the
    rank-1 description, and on the synthetic corpus what it should name (``truths``), its kind and
    the count its sentence names; BLEU per rank and the listing's lines."""

    bleu: RankedBleu
    generated: list = field(default_factory=list)
    descriptions: list[str] = field(default_factory=list)
    ranked_descriptions: list[list[str]] = field(default_factory=list)
    truths: list[dict[str, Any]] = field(default_factory=list)
    kinds: list[str] = field(default_factory=list)
    named_counts: list[int | None] = field(default_factory=list)
    named_directions: list[str | None] = field(default_factory=list)
    step_sentences: list[tuple[int, StepSentence]] = field(default_factory=list)  # (row, the sentence of steps)
    single: list[bool] = field(default_factory=list)  # per row: the motion is of one action
    lines: list[str] = field(default_factory=list)

    def one_action(self) -> RoundTrip:
        """The rows of motions of one action only (this round trip itself off a corpus of steps)."""
        if all(self.single):
            return self
        keep = [i for i, one in enumerate(self.single) if one]
        pick = lambda rows: [rows[i] for i in keep] if len(rows) == len(self.single) else rows  # noqa: E731
        return replace(self, generated=pick(self.generated), descriptions=pick(self.descriptions),
                       ranked_descriptions=pick(self.ranked_descriptions), truths=pick(self.truths),
                       kinds=pick(self.kinds), named_counts=pick(self.named_counts),
                       named_directions=pick(self.named_directions), single=[True] * len(keep))  # fmt: skip


def _synthetic_figures(results: dict[str, Any], semantic: dict[str, Any], judges: Judges, dm: Any, split: str,
                       trip: RoundTrip) -> None:  # fmt: skip
    """The judge's, the statistics' and the semantic figures of the split's sentences of one action
    (on a corpus of several steps the others have their own figures: ``step_generation``)."""
    from m2l_l2m.data.synthetic import semantic_accuracy

    one = trip.one_action()
    if judges.kinds is not None and one.kinds and len(one.kinds) == len(one.generated):
        judges.judge_split(results, dm, split, one)
    if judges.steps is not None and trip.step_sentences:
        rows = [replace(s, generated=trip.generated[k][0]) for k, s in trip.step_sentences]
        results.setdefault("step_generation", {})[split] = step_generation_figures(judges.steps, rows)
    if one.truths and len(one.truths) == len(one.descriptions):
        semantic[split] = semantic_accuracy(one.descriptions, one.truths)
        semantic[split].update(_sentence_directions(one))
        semantic[split].update(ranks_kinds(one.ranked_descriptions, [t["kind"] for t in one.truths]))


def _round_trip(cfg: DictConfig, module: Any, describer: Any, dm: Any, split: str, device: torch.device,
                collector: ProtocolCollector | None) -> RoundTrip:  # fmt: skip
    """Generate and describe the split's sentences (at most ``max_sentences``), batch by batch;
    the generated motions also go to the protocol's ``collector``."""
    from m2l_l2m.data.synthetic import attributes

    corpus = dm.corpus
    position = {motion_id: k for k, motion_id in enumerate(corpus.motion_ids)}
    trip, seen = RoundTrip(RankedBleu(module.generation_config.width)), 0
    for batch in progress_over(dm.eval_dataloader(split, "annotations"), f"{split}: round trip"):
        if cfg.max_sentences is not None and seen >= cfg.max_sentences:
            break
        seen += len(batch)
        words, lengths = batch.words.to(device), batch.word_lengths.to(device)
        result, ranked = module.generate_and_describe(words, lengths, describer=describer)
        if collector is not None:
            collector.add(batch, result)
        trip.bleu.update([[d.text for d in r] for r in ranked], batch.references)
        trip.generated += ranked_joints(result)
        for row, (motion_id, text, refs, r) in enumerate(zip(batch.motion_ids, batch.texts, batch.references, ranked)):
            truth = corpus.meta[position[motion_id]].get("synthetic")
            _keep_steps(trip, truth, text, batch, row)
            trip.single.append(not (truth or {}).get("steps"))
            trip.descriptions.append(r[0].text)
            trip.ranked_descriptions.append([d.text for d in r])
            if truth is not None:
                trip.kinds.append(truth["kind"])
                named = attributes(text)
                trip.named_counts.append(read_count(text))  # not the token model's count input's reading
                trip.named_directions.append(named["direction"])
                trip.truths.append({k: named[k] if named[k] is not None else truth.get(k) for k in named})
            described = [{"text": d.text, "log_prob": d.log_prob} for d in r]
            trip.lines.append(json.dumps({"id": motion_id, "split": split, "sentence": text, "references": refs,
                                          "roundtrip": described}))  # fmt: skip
    return trip


def _keep_steps(trip: RoundTrip, truth: dict[str, Any] | None, text: str, batch: Any, row: int) -> None:
    """A sentence of a motion of several steps that names two or more goes to ``step_sentences``
    with its recording (the generated motion is added when the split's figures are made)."""
    if truth and truth.get("steps"):
        recorded = batch.motion[row, : int(batch.motion_lengths[row]), :-1].cpu().numpy()
        if (sentence := step_sentence(truth, text, recorded)) is not None:
            trip.step_sentences.append((len(trip.descriptions), sentence))


def _sentence_directions(trip: RoundTrip) -> dict[str, Any]:
    """The direction score over the sentences that name a direction only (``sentence_direction``,
    ``sentence_direction_named``): a sentence that names none cannot tell the generator which way
    its recording went, yet the direction score asks for it (``research/direction_sources.py``)."""
    from m2l_l2m.data.synthetic import semantic_accuracy

    rows = [i for i, direction in enumerate(trip.named_directions) if direction is not None]
    named = semantic_accuracy([trip.descriptions[i] for i in rows], [trip.truths[i] for i in rows])
    return {"sentence_direction": named["direction"], "sentence_direction_named": named["direction_named"]}


def ranks_kinds(ranked_descriptions: list[list[str]], kinds: list[str]) -> dict[str, Any]:
    """Do all W generated motions of a sentence keep its kind, as the round trip's describer reads
    them? Per sentence the rank-1 description of each of its W motions (best motion first) and the
    true kind -> ``kind_by_rank`` [W] (share of sentences whose motion of that rank is described
    as the kind) and ``kind_all_ranks`` (share whose W motions all are); the independent judge's
    view of the same is ``kind_fidelity``'s ``all``."""
    from m2l_l2m.data.synthetic import attributes

    if not kinds:
        return {"kind_by_rank": [], "kind_all_ranks": None}
    right = [[attributes(text)["kind"] == kind for text in texts] for texts, kind in zip(ranked_descriptions, kinds)]
    width = min(len(r) for r in right)
    return {"kind_by_rank": [sum(r[i] for r in right) / len(right) for i in range(width)],
            "kind_all_ranks": sum(all(r) for r in right) / len(right)}  # fmt: skip


def _describer_bleu(module: Any, describer: Any, dm: Any, split: str, device: torch.device) -> list[float]:
    """BLEU per rank of the describer on the split's recorded motions (the round trip's yardstick)."""
    bleu = RankedBleu(describer.decoding_config.width)
    for batch in dm.eval_dataloader(split, "motions"):
        motion = reader_input(batch.motion, module.layout, module.norm, describer.layout, describer.norm)
        ranked = describer.describe(motion.to(device), batch.motion_lengths.to(device))
        bleu.update([[d.text for d in r] for r in ranked], batch.references)
    return bleu.compute()


@dataclass
class Judges:
    """The synthetic corpus's judges of generated motions, fit on the recorded training motions: the
    kind judge, one of the joint angles alone (with a root block: comparable with a model without
    one) and the repetition counter. All None off the synthetic corpus."""

    kinds: Any = None
    joints: Any = None
    counter: CycleCounter | None = None
    n_joints: int = 0
    steps: Any = None  # the step reader, on a corpus of motions of several steps

    @classmethod
    def fit(cls, dm: Any, layout: Any) -> Judges:
        corpus = dm.corpus
        if not synthetic_kinds(corpus, corpus.splits["train"]):
            return cls()
        kinds = train_kind_judge(dm)
        train_motions, train_kinds = recorded_motions(dm, "train")
        counter = CycleCounter().fit(train_motions, train_kinds, synthetic_counts(corpus, "train"))
        n_joints = len(layout.joints)
        joints = train_kind_judge(dm, n_joints) if layout.has_root else None
        return cls(kinds, joints, counter, n_joints, train_step_reader(dm) if has_steps(corpus) else None)

    def judge_split(self, results: dict[str, Any], dm: Any, split: str, trip: RoundTrip) -> None:
        """The split's kind fidelity, statistics by kind, rank spread and count fidelity, into ``results``."""
        generated, kinds = trip.generated, trip.kinds
        results["kind_fidelity"][split] = kind_fidelity(self.kinds, generated, kinds)
        if self.joints is not None:
            only_joints = [[m[:, : self.n_joints] for m in motions] for motions in generated]
            results["kind_fidelity_joints"][split] = kind_fidelity(self.joints, only_joints, kinds)
        recorded, recorded_kinds = recorded_motions(dm, split)
        recorded_counts = synthetic_counts(dm.corpus, split)
        one = [i for i, kind in enumerate(recorded_kinds) if is_one_action(kind)]
        recorded, recorded_kinds = [recorded[i] for i in one], [recorded_kinds[i] for i in one]
        recorded_counts = [recorded_counts[i] for i in one]
        rank1 = [motions[0] for motions in generated]
        results["generated_vs_recorded"][split] = compare_by_kind(rank1, kinds, recorded, recorded_kinds)
        results["rank_spread"][split] = rank_spread(generated, kinds, recorded, recorded_kinds)
        results["count_fidelity"][split] = count_fidelity(self.counter, rank1, trip.named_counts, kinds, recorded,
                                                          recorded_kinds, recorded_counts)  # fmt: skip


def protocol_collector(cfg: DictConfig, module: Any, device: torch.device, dm: Any = None) -> ProtocolCollector | None:
    """The protocol's collector when ``protocol.evaluator`` is set (its split checked first)."""
    if not cfg.protocol.evaluator:
        return None
    if cfg.protocol.split not in cfg.splits:
        raise ConfigError(f"protocol.split={cfg.protocol.split} is not among splits={list(cfg.splits)}")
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
