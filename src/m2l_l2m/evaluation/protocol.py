"""The field's protocol: a trained evaluator embeds the sentences, the recorded motions and the generated ones
(:mod:`m2l_l2m.metrics.protocol`); ``protocol.json`` (its table: :mod:`m2l_l2m.evaluation.reports`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf

from m2l_l2m.checkpoints import resolve_checkpoint_path
from m2l_l2m.data.humanml3d_units import column_means, units_warnings
from m2l_l2m.errors import UsageError
from m2l_l2m.evaluation.common import datamodule_for, write_outputs
from m2l_l2m.evaluation.reports import evaluator_markdown
from m2l_l2m.lit.l2m_module import reader_input
from m2l_l2m.lit.loading import load_module
from m2l_l2m.metrics.protocol import BATCH, MULTIMODALITY_PAIRS, protocol_row


class ProtocolCollector:
    """Embeds, batch by batch, what the round trip already has: the sentences, their recorded motions
    and the rank-1 generated motions; then the rows of the protocol.

    :param evaluator: an :class:`~m2l_l2m.lit.evaluator_module.EvaluatorModule` or the published
        evaluator (:class:`~m2l_l2m.metrics.published_judge.PublishedJudge`): ``layout``, ``norm``,
        ``embed_sentences`` and ``embed_motions``.
    :param layout, norm: the generator's motion columns and z-scoring (its data module's).
    """

    def __init__(self, evaluator: Any, layout: Any, norm: Any, device: torch.device) -> None:
        self.evaluator, self.layout, self.norm, self.device = evaluator.to(device).eval(), layout, norm, device
        self.text: list[torch.Tensor] = []
        self.real: list[torch.Tensor] = []
        self.generated: list[torch.Tensor] = []
        self.generated_sums: np.ndarray | None = None  # the generated frames' raw features, summed per column
        self.generated_frames = 0

    def embed_motions(self, motion: torch.Tensor, lengths: torch.Tensor, generated: bool = False) -> torch.Tensor:
        """Unit embeddings [N, E] of the generator's motions [N, T, F+1] with [N] lengths;
        ``generated``: their raw features also go into the units check (:meth:`units_warnings`)."""
        e = self.evaluator
        frames = reader_input(motion.float().cpu(), self.layout, self.norm, e.layout, e.norm)
        if generated:
            self._add_to_units(frames[..., : e.layout.width], lengths)
        with torch.no_grad():
            return e.embed_motions(frames.to(self.device), lengths.clamp(min=1).to(self.device)).cpu()

    def _add_to_units(self, frames: torch.Tensor, lengths: torch.Tensor) -> None:
        """Sums per column of the evaluator's z-scores [N, T, D] over real frames (their raw means
        follow from the mean z-score: z-scoring is linear)."""
        real = (torch.arange(frames.shape[1])[None, :] < lengths.cpu()[:, None])[..., None]
        sums = (frames.double() * real).sum((0, 1)).numpy()
        self.generated_sums = sums if self.generated_sums is None else self.generated_sums + sums
        self.generated_frames += int(real.sum())

    def units_warnings(self) -> list[str]:
        """:func:`~m2l_l2m.data.humanml3d_units.units_warnings` of the generated motions so far
        against the evaluator's Mean (none outside Guo's layout or before any generated frame)."""
        if self.generated_sums is None or not self.generated_frames:
            return []
        width = len(self.generated_sums)
        norm = self.evaluator.norm
        mean, std = (np.asarray(v, dtype=np.float64)[:width] for v in (norm.mean, norm.std))
        return units_warnings(self.generated_sums / self.generated_frames * std + mean, mean)

    def add_recorded(self, batch: Any) -> None:
        """A batch's sentences and their recorded motions."""
        with torch.no_grad():
            self.text.append(self.evaluator.embed_sentences(list(batch.texts)).cpu())
        self.real.append(self.embed_motions(batch.motion, batch.motion_lengths))

    def add(self, batch: Any, result: Any) -> None:
        """A round-trip batch and the generator's result for it (frames [B, W, T, F+1], lengths [B, W]):
        its sentences, recorded motions and rank-1 generated motions."""
        self.add_recorded(batch)
        self.generated.append(self.embed_motions(result.frames[:, 0], result.lengths[:, 0], generated=True))

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        """Embeddings [N, E] of the sentences and of their recorded motions, so far."""
        return torch.cat(self.text).numpy(), torch.cat(self.real).numpy()

    def rows(self, name: str, reference: np.ndarray, groups: np.ndarray | None, times: int) -> dict[str, Any]:
        """The ``real`` row (the sentences' recorded motions; FID against ``reference``, recorded
        training motions) and the row of the model ``name``."""
        (text, real), generated = self.recorded(), torch.cat(self.generated).numpy()
        if len(text) < BATCH:
            raise UsageError(f"the protocol needs at least {BATCH} sentences, got {len(text)}")
        return {
            "sentences": len(text),
            "times": times,
            "real": protocol_row(text, real, reference, times=times),
            "models": {name: protocol_row(text, generated, real, groups=groups, times=times)},
            "units_warnings": self.units_warnings(),
        }


def recorded_embeddings(collector: ProtocolCollector, dm: Any, split: str, limit: int | None = None) -> np.ndarray:
    """Embeddings [N, E] of a split's recorded motions (each motion once)."""
    out = []
    for batch in dm.eval_dataloader(split, "motions"):
        out.append(collector.embed_motions(batch.motion, batch.motion_lengths))
        if limit is not None and sum(len(x) for x in out) >= limit:
            break
    return torch.cat(out).numpy()


def multimodality_groups(collector: ProtocolCollector, module: Any, dm: Any, split: str, sentences: int,
                         per_sentence: int) -> np.ndarray:  # fmt: skip
    """Embeddings [S, G, E] of ``per_sentence`` generations (seeded sampling, two calls of G/2 ranks)
    for each of the first ``sentences`` sentences of ``split``."""
    groups: list[torch.Tensor] = []
    width = max(per_sentence // 2, MULTIMODALITY_PAIRS)
    for batch in dm.eval_dataloader(split, "annotations"):
        take = min(sentences - sum(len(g) for g in groups), len(batch))
        if take <= 0:
            break
        words, lengths = batch.words[:take].to(collector.device), batch.word_lengths[:take].to(collector.device)
        per_call = []
        for seed in (0, 1):
            result = module.generate(words, lengths, width=width, seed=seed)
            b, w = result.lengths.shape
            flat = collector.embed_motions(result.frames.reshape(b * w, *result.frames.shape[2:]),
                                           result.lengths.reshape(-1))  # fmt: skip
            per_call.append(flat.reshape(b, w, -1))
        groups.append(torch.cat(per_call, dim=1))
    return torch.cat(groups).numpy()


def is_published(evaluator: Any) -> bool:
    """Whether the judge is Guo et al.'s published evaluator (not one trained here)."""
    from m2l_l2m.metrics.published_judge import PublishedJudge

    return isinstance(evaluator, PublishedJudge)


def load_evaluator(path: str, device: torch.device, word_vectors: str | None = None, dm: Any = None) -> Any:
    """The protocol's judge: Guo et al.'s published evaluator where ``path`` is their ``finest.tar``
    (or a folder holding it; ``word_vectors`` then names their GloVe folder, and the sentences' POS
    tags come from ``dm``'s corpus where it kept them), else an evaluator trained here."""
    from m2l_l2m.metrics.published_judge import find_checkpoint, load_published_judge

    if find_checkpoint(path) is None:
        return load_module(resolve_checkpoint_path(path), "evaluator", device)
    corpus = getattr(dm, "corpus", None)
    judge = load_published_judge(path, word_vectors, corpus.norm if corpus is not None else None, device)
    for meta in corpus.meta if corpus is not None else []:
        judge.tokens.update({t: tokens.split() for t, tokens in meta.get("tokens", {}).items()})
    return judge


def write_protocol(out_dir: Path, protocol: dict[str, Any]) -> None:
    (out_dir / "protocol.json").write_text(json.dumps(protocol, indent=2))


def evaluate_evaluator(cfg: Any, out_dir: Path, device: torch.device) -> dict[str, Any]:
    """``m2l-eval`` on an evaluator checkpoint: the protocol's Real row on each split's recorded
    pairs (FID against the recorded training motions), and a control row where every sentence is
    paired with a recorded motion of another sentence, so that the retrieval has a floor to beat."""

    evaluator = load_evaluator(cfg.ckpt_path, device)
    state = evaluator.hparams.data_state
    dm = datamodule_for(state["data_config"], OmegaConf.to_container(cfg.data), cfg.batch_size)
    reference = recorded_embeddings(ProtocolCollector(evaluator, evaluator.layout, evaluator.norm, device), dm, "train")
    results: dict[str, Any] = {"task": "evaluator", "checkpoint": str(cfg.ckpt_path), "real": {}, "mismatched": {}}
    for split in cfg.splits:
        collector = ProtocolCollector(evaluator, evaluator.layout, evaluator.norm, device)
        for batch in dm.eval_dataloader(split, "annotations"):
            collector.add_recorded(batch)
        text, real = collector.recorded()
        if len(text) < BATCH:
            raise UsageError(f"the {split} split has {len(text)} sentences: the protocol needs at least {BATCH}")
        shuffled = real[np.random.default_rng(0).permutation(len(real))]
        results["real"][split] = protocol_row(text, real, reference, times=cfg.protocol.repeats)
        results["mismatched"][split] = protocol_row(text, shuffled, reference, times=cfg.protocol.repeats)
        results["real"][split]["sentences"] = len(text)
    write_outputs(out_dir, results, evaluator_markdown(results), "evaluator.jsonl", [])
    return results


def _folder_pairs(path: str) -> tuple[list[str], list[np.ndarray], list[str]]:
    """(sentence, raw features [T, D], the file's motion ID) for every caption of a HumanML3D-layout
    folder; captioned spans cut at the layout's frame rate."""
    from m2l_l2m.data.humanml3d import feature_width, frame_rate_of, is_humanml3d, iter_humanml3d
    from m2l_l2m.data.text import normalize

    if not is_humanml3d(path):
        raise FileNotFoundError(f"{path}: expected a folder in the HumanML3D layout (new_joint_vecs/, texts/)")
    texts, motions, parents = [], [], []
    for record in iter_humanml3d(path, frame_rate=frame_rate_of(feature_width(path))):
        for text in record.annotations:
            texts.append(normalize(text))
            motions.append(record.features)
            parents.append(record.parent)
    return texts, motions, parents


def _in_split(pairs: tuple[list[str], list[np.ndarray], list[str]], path: str, split: str) -> tuple[list, list]:
    """The (sentences, motions) of ``pairs`` whose motion the folder's ``split`` list names (all
    of them where the folder has no split lists)."""
    from m2l_l2m.data.humanml3d import read_splits

    lists = read_splits(path)
    keep = set(lists[split]) if lists else None
    chosen = [(t, m) for t, m, p in zip(*pairs, strict=True) if keep is None or p in keep]
    return [t for t, _ in chosen], [m for _, m in chosen]


def _embed_folder(collector: ProtocolCollector, texts: list[str], motions: list[np.ndarray],
                  with_text: bool) -> tuple[np.ndarray | None, np.ndarray]:  # fmt: skip
    from m2l_l2m.data.motion import pad_motions

    text_out, motion_out = [], []
    for start in range(0, len(motions), 64):
        motion, lengths = pad_motions([torch.from_numpy(m) for m in motions[start : start + 64]])
        motion_out.append(collector.embed_motions(motion, lengths))
        if with_text:
            with torch.no_grad():
                text_out.append(collector.evaluator.embed_sentences(texts[start : start + 64]).cpu())
    return (torch.cat(text_out).numpy() if with_text else None), torch.cat(motion_out).numpy()


def protocol_of_folders(generated: str, real: str, evaluator: Any, evaluator_path: str, split: str = "test",
                        times: int = 20) -> dict[str, Any]:  # fmt: skip
    """The protocol for a folder of generated motions (HumanML3D layout: ``new_joint_vecs/<id>.npy``
    unnormalised, ``texts/<id>.txt`` whose captions are the sentences they were generated from),
    against the recorded ``split`` of ``real`` (same layout). MultiModality where sentences have 10
    or more generations each (their largest common number).

    :raises ValueError: when the widths differ from the evaluator's, or there are fewer than 32 sentences.
    """
    from m2l_l2m.data.motion import NormStats

    width = evaluator.layout.width
    raw = NormStats(np.zeros(width, np.float32), np.ones(width, np.float32))  # the files are not z-scored
    collector = ProtocolCollector(evaluator, evaluator.layout, raw, torch.device("cpu"))
    gen_texts, gen_motions, _ = _folder_pairs(generated)
    recorded_pairs = _folder_pairs(real)  # read once, then cut into the split and the training motions
    real_texts, real_motions = _in_split(recorded_pairs, real, split)
    train_texts, train_motions = _in_split(recorded_pairs, real, "train")
    for name, motions in (("generated", gen_motions), ("real", real_motions)):
        if motions and motions[0].shape[1] != width:
            raise UsageError(f"the {name} motions have {motions[0].shape[1]} features, the evaluator reads {width}")
    if min(len(gen_texts), len(real_texts)) < BATCH:
        raise UsageError(f"the protocol needs at least {BATCH} sentences: {len(gen_texts)} generated, "
                         f"{len(real_texts)} recorded in {split}")  # fmt: skip
    gen_text, gen = _embed_folder(collector, gen_texts, gen_motions, True)
    real_text, recorded = _embed_folder(collector, real_texts, real_motions, True)
    _, reference = _embed_folder(collector, train_texts, train_motions, False)
    groups = _generation_groups(gen_texts, gen)
    return {
        "sentences": len(gen_texts),
        "times": times,
        "split": split,
        "real": protocol_row(real_text, recorded, reference, times=times),
        "models": {Path(generated).name: protocol_row(gen_text, gen, recorded, groups=groups, times=times)},
        "evaluator": evaluator_path,
        "published": is_published(evaluator),
        "units_warnings": units_warnings(column_means(gen_motions), np.asarray(evaluator.norm.mean)),
    }


def _generation_groups(texts: list[str], embeddings: np.ndarray) -> np.ndarray | None:
    """[S, G, E]: the sentences with at least 10 generations, G the smallest such count; else None."""
    by_text: dict[str, list[int]] = {}
    for i, t in enumerate(texts):
        by_text.setdefault(t, []).append(i)
    many = [rows for rows in by_text.values() if len(rows) >= MULTIMODALITY_PAIRS]
    if not many:
        return None
    count = min(len(rows) for rows in many)
    return np.stack([embeddings[rows[:count]] for rows in many])
