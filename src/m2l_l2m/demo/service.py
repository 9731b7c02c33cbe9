"""What the demo page does, without the page: generate ranked motions for a sentence, describe a
motion file, with their animations. Models are loaded once; every answer is a plain dataclass, and
bad input is a message in it, never an exception (the server stays up)."""

from __future__ import annotations

import multiprocessing
import tempfile
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from m2l_l2m.data.errors import DataFormatError

MAX_UPLOAD_BYTES = 16 * 2**20  # a 30 s KIT-ML motion is about 1 MiB of MMM XML
MAX_WIDTH = 10
MAX_CORPUS_CHOICES = 200


@dataclass
class RankedMotion:
    """One generated motion: its rank, log-likelihood, length, MMM file, animation and round-trip text."""

    rank: int
    log_likelihood: float
    seconds: float
    mmm: Path
    animation: Path
    description: str | None = None

    @property
    def caption(self) -> str:
        said = f' — "{self.description}"' if self.description else ""
        return f"{self.rank}. log p = {self.log_likelihood:.1f}, {self.seconds:.1f} s{said}"


@dataclass
class GenerateAnswer:
    message: str = ""
    unknown_words: list[str] = field(default_factory=list)
    motions: list[RankedMotion] = field(default_factory=list)
    archive: Path | None = None  # a zip of the MMM files
    seconds: float = 0.0


@dataclass
class DescribeAnswer:
    message: str = ""
    motion_id: str = ""
    descriptions: list[tuple[str, float]] = field(default_factory=list)  # (text, log p), best first
    animation: Path | None = None
    annotations: list[str] | None = None  # the corpus's own annotations of a picked motion
    seconds: float = 0.0


class DemoService:
    """The two models behind the page (either may be None) and the corpus the m2l model was trained on.

    :param workdir: where answers' files go (one folder per answer); a temporary folder when None.
    """

    def __init__(
        self,
        l2m_module: Any = None,
        m2l_module: Any = None,
        workdir: str | Path | None = None,
        corpus: str | Path | None = None,
        fps: float = 10.0,
        render_workers: int = 0,
    ) -> None:
        if l2m_module is None and m2l_module is None:
            raise ValueError("the demo needs at least one checkpoint (--l2m or --m2l)")
        if l2m_module is not None and m2l_module is not None:
            from m2l_l2m.lit.l2m_module import check_judge

            check_judge(l2m_module.layout, m2l_module.layout)  # the round-trip descriptions need it
        self.l2m, self.m2l, self.fps = l2m_module, m2l_module, fps
        self.workdir = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="m2l-demo-"))
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.corpus = Path(corpus) if corpus else None
        self._corpus_ids: list[tuple[str, str]] | None = None
        self._count = 0
        # matplotlib draws one figure at a time per process: W animations render in parallel in
        # worker processes (spawned once, warmed up at start), or here with render_workers=0
        self._pool = None
        if render_workers > 0:
            self._pool = ProcessPoolExecutor(render_workers, mp_context=multiprocessing.get_context("spawn"))
            for future in [self._pool.submit(_warm_up) for _ in range(render_workers)]:
                future.result()

    def _render(self, jobs: list[tuple[Any, Path]]) -> None:
        """Animate each (clip, path) into its GIF."""
        from m2l_l2m.analysis.render import render_animation

        if self._pool is None:
            for clip, path in jobs:
                render_animation([clip], path, fps=self.fps)
            return
        for future in [self._pool.submit(render_animation, [clip], path, self.fps) for clip, path in jobs]:
            future.result()

    def _answer_folder(self, kind: str) -> Path:
        self._count += 1
        folder = self.workdir / f"{kind}_{self._count:05d}"
        folder.mkdir(parents=True, exist_ok=True)
        return folder

    # -- language to motion -------------------------------------------------------------------------
    def generate(self, sentence: str, width: int = 5, seed: int = 0) -> GenerateAnswer:
        """W ranked motions of a sentence, each animated, with its round-trip description."""
        from m2l_l2m.analysis.render import clip_from_mmm
        from m2l_l2m.data.mmm import write_mmm
        from m2l_l2m.data.text import tokenize
        from m2l_l2m.decoding.generate import to_mmm, to_radians

        started = time.perf_counter()
        if self.l2m is None:
            return GenerateAnswer("No language-to-motion checkpoint is loaded (start the demo with --l2m).")
        tokens = tokenize(sentence or "")
        if not tokens:
            return GenerateAnswer("Type a sentence first, e.g. “a person walks forward slowly”.")
        unknown = list(dict.fromkeys(self.l2m.vocab.unknown(tokens)))  # each once, in order
        if set(tokens) <= set(unknown):
            return GenerateAnswer(f"None of the words are in the model's vocabulary ({', '.join(unknown)}); "
                                  "try one of the examples.", unknown)  # fmt: skip
        width = int(min(max(int(width), 1), MAX_WIDTH))
        ids = torch.tensor([self.l2m.vocab.encode(tokens)])
        lengths = torch.tensor([ids.shape[1]])
        settings = {"width": width, "seed": int(seed)}
        with torch.no_grad():
            if self.m2l is not None:
                result, described = self.l2m.generate_and_describe(ids, lengths, self.m2l, **settings)
                descriptions: list[str | None] = [d.text for d in described[0]]
            else:
                result, descriptions = self.l2m.generate(ids, lengths, **settings), [None] * width
        folder = self._answer_folder("generate")
        layout = self.l2m.layout
        motions, jobs = [], []
        for k in range(result.frames.shape[1]):
            frames = max(int(result.lengths[0, k]), 1)
            motion = to_mmm(to_radians(result.frames[0, k], frames, self.l2m.norm), layout)
            mmm = folder / f"rank{k + 1}_mmm.xml"
            write_mmm(motion, mmm)
            ranked = RankedMotion(k + 1, float(result.scores[0, k]), frames / 10, mmm, folder / f"rank{k + 1}.gif",
                                  descriptions[k])  # fmt: skip
            jobs.append((clip_from_mmm(motion, f"{k + 1}. log p {ranked.log_likelihood:.0f}"), ranked.animation))
            motions.append(ranked)
        self._render(jobs)
        archive = folder / "motions_mmm.zip"
        with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
            for m in motions:
                z.write(m.mmm, m.mmm.name)
        message = f"not in the vocabulary (read as unknown): {', '.join(unknown)}" if unknown else ""
        return GenerateAnswer(message, unknown, motions, archive, time.perf_counter() - started)

    # -- motion to language -------------------------------------------------------------------------
    def corpus_choices(self) -> list[tuple[str, str]]:
        """(label, motion ID) of the corpus's annotated motions, at most :data:`MAX_CORPUS_CHOICES`."""
        if self._corpus_ids is None:
            from m2l_l2m.data.inputs import iter_motion_inputs

            self._corpus_ids = []
            if self.corpus is not None and self.corpus.exists():
                for item in iter_motion_inputs(self.corpus, on_error="skip"):
                    if item.annotations:
                        self._corpus_ids.append((f"{item.id}: {item.annotations[0]}", item.id))
                    if len(self._corpus_ids) >= MAX_CORPUS_CHOICES:
                        break
        return self._corpus_ids

    def describe(
        self, upload: str | Path | None = None, corpus_id: str | None = None, width: int = 5
    ) -> DescribeAnswer:
        """Ranked descriptions of an uploaded MMM file, or of a motion of the corpus (with its annotations)."""
        from m2l_l2m.analysis.render import clip_from_mmm, render_animation
        from m2l_l2m.data.inputs import checkpoint_model_input, iter_motion_inputs, read_motion_file
        from m2l_l2m.data.motion import pad_motions

        started = time.perf_counter()
        if self.m2l is None:
            return DescribeAnswer("No motion-to-language checkpoint is loaded (start the demo with --m2l).")
        try:
            if upload:
                path = Path(upload)
                if path.is_file() and path.stat().st_size > MAX_UPLOAD_BYTES:
                    return DescribeAnswer(f"{path.name}: {path.stat().st_size / 2**20:.1f} MiB is larger than the "
                                          f"{MAX_UPLOAD_BYTES // 2**20} MiB limit for an upload")  # fmt: skip
                item = read_motion_file(path)
            elif corpus_id:
                if self.corpus is None:
                    return DescribeAnswer("This checkpoint's corpus is not on this machine.")
                item = next(iter(iter_motion_inputs(self.corpus, ids=[corpus_id])))
            else:
                return DescribeAnswer("Upload an MMM motion file (.xml) or pick a motion of the corpus.")
            state = self.m2l.hparams.data_state
            features = checkpoint_model_input(item, state, self.m2l.norm)
        except (DataFormatError, ValueError, FileNotFoundError, OSError) as err:
            return DescribeAnswer(f"Cannot read this motion: {_short(err)}")
        width = int(min(max(int(width), 1), MAX_WIDTH))
        motion, lengths = pad_motions([torch.from_numpy(features)])  # + the active flag
        with torch.no_grad():
            ranked = self.m2l.describe(motion, lengths, width=width)[0]
        folder = self._answer_folder("describe")
        animation = render_animation([clip_from_mmm(item.motion, item.id)], folder / f"{item.id}.gif", fps=self.fps)
        return DescribeAnswer("", item.id, [(d.text, d.log_prob) for d in ranked], Path(animation),
                              item.annotations if corpus_id else None, time.perf_counter() - started)  # fmt: skip

    def close(self) -> None:
        """Stop the render workers."""
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None


def _warm_up() -> None:
    """Import the renderer in a worker (the first animation need not wait for matplotlib)."""
    import m2l_l2m.analysis.render  # noqa: F401


def _short(err: BaseException, limit: int = 300) -> str:
    text = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    return text if len(text) <= limit else text[: limit - 1] + "…"
