"""What the demo page does, without the page: generate ranked motions for a sentence, describe a
motion file, with their animations. Models are loaded once; every answer is a plain dataclass, and
bad input is a message in it, never an exception (the server stays up)."""

from __future__ import annotations

import multiprocessing
import os
import tempfile
import threading
import time
import zipfile
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.demo.workdir import MB, AnswerStore
from m2l_l2m.errors import UsageError

MAX_UPLOAD_BYTES = 16 * 2**20  # a 30 s KIT-ML motion is about 1 MiB of MMM XML
MAX_WIDTH = 10
MAX_CORPUS_CHOICES = 200
ARCHIVE_NAME = "motions_mmm.zip"


@dataclass
class RankedMotion:
    """One generated motion: its rank, log-likelihood, length, MMM file's name in the answer's zip,
    animation and round-trip text."""

    rank: int
    log_likelihood: float
    seconds: float
    mmm: str
    animation: Path
    description: str | None = None

    @property
    def caption(self) -> str:
        said = f' — "{self.description}"' if self.description else ""
        return f"{self.rank}. log p = {self.log_likelihood:.1f}, {self.seconds:.1f} s{said}"


def reading_message(by_vector: list[str], unknown: list[str], read_as: dict[str, str] | None = None) -> str:
    """The line under an answer that says which words the model read through its lexicon (as which
    training word), which by their vectors only and which it could not read at all ("" when it knew
    every word from training)."""
    parts = [f"read through WordNet: {', '.join(f'{w} as {t}' for w, t in read_as.items())}"] if read_as else []
    parts += [f"read by their word vectors only (not in training): {', '.join(by_vector)}"] if by_vector else []
    parts += [f"not in the vocabulary (read as unknown): {', '.join(unknown)}"] if unknown else []
    return "; ".join(parts)


@dataclass
class GenerateAnswer:
    message: str = ""
    unknown_words: list[str] = field(default_factory=list)
    motions: list[RankedMotion] = field(default_factory=list)
    archive: Path | None = None  # a zip of the MMM files
    seconds: float = 0.0
    generator: str = ""  # the name of the model that wrote them
    vector_words: list[str] = field(default_factory=list)  # read by their pretrained vectors only (not in training)


@dataclass
class DescribeAnswer:
    message: str = ""
    motion_id: str = ""
    descriptions: list[tuple[str, float]] = field(default_factory=list)  # (text, log p), best first
    animation: Path | None = None
    annotations: list[str] | None = None  # the corpus's own annotations of a picked motion
    seconds: float = 0.0


GENERATOR_LABELS = {"L2MModule": "mixture density", "L2MTokensModule": "motion tokens"}


def generator_label(module: Any, run: str | Path | None = None) -> str:
    """How the page names a language-to-motion model: its kind, and the run it comes from."""
    kind = GENERATOR_LABELS.get(type(module).__name__, type(module).__name__)
    return f"{kind} ({Path(run).name})" if run else kind


class DemoService:
    """The models behind the page and the corpus the describer was trained on.

    :param l2m_module: a language-to-motion module, or several by the name the page shows them
        under (the first is the default); None for none.
    :param m2l_module: the motion-to-language module of the Describe tab, also the first one tried
        for the round trip; None for none.
    :param roundtrip_describers: more motion-to-language modules; each generator's round trip uses the
        first of ``m2l_module`` and these that reads what it writes (a root-block describer cannot
        read a generator without the root block).
    :param workdir: where answers' files go (one folder per answer); a temporary folder when None.
    :param max_workdir_mb: the answers' size limit in MB (None: none); see :class:`AnswerStore`.
    :param keep_minutes: answers older than this are removed (None: kept).
    """

    def __init__(
        self,
        l2m_module: Any = None,
        m2l_module: Any = None,
        workdir: str | Path | None = None,
        corpus: str | Path | None = None,
        fps: float = 10.0,
        render_workers: int = 0,
        roundtrip_describers: Sequence[Any] = (),
        max_workdir_mb: float | None = None,
        keep_minutes: float | None = None,
    ) -> None:
        generators = l2m_module if isinstance(l2m_module, Mapping) else (
            {generator_label(l2m_module): l2m_module} if l2m_module is not None else {})  # fmt: skip
        if not generators and m2l_module is None:
            raise UsageError("the demo needs at least one checkpoint (--l2m or --m2l)")
        self.generators: dict[str, Any] = dict(generators)
        self.default_generator = next(iter(self.generators), None)
        self.l2m = self.generators.get(self.default_generator) if self.default_generator else None
        self.m2l, self.fps = m2l_module, fps
        describers = [d for d in (m2l_module, *roundtrip_describers) if d is not None]
        self.roundtrip = {name: _first_reader(module, describers) for name, module in self.generators.items()}
        workdir = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="m2l-demo-"))
        self.store = AnswerStore(
            workdir,
            max_bytes=int(max_workdir_mb * MB) if max_workdir_mb is not None else None,
            keep_seconds=keep_minutes * 60 if keep_minutes is not None else None,
        )
        self.workdir = self.store.root
        self.corpus = Path(corpus) if corpus else None
        self._corpus_ids: list[tuple[str, str]] | None = None
        # matplotlib draws one figure at a time per process: W animations render in parallel in
        # worker processes (spawned once, warmed up at start; each ends itself when this process
        # is gone), or here with render_workers=0
        self._pool = None
        if render_workers > 0:
            self._pool = ProcessPoolExecutor(render_workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_end_with_parent, initargs=(os.getpid(),))  # fmt: skip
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

    # -- language to motion -------------------------------------------------------------------------
    def generate(
        self, sentence: str, width: int = 5, seed: int = 0, generator: str | None = None, visitor: str | None = None
    ) -> GenerateAnswer:
        """W ranked motions of a sentence by ``generator`` (a name of :attr:`generators`; None: the
        default), each animated, with its round-trip description. ``visitor`` (the page's session)
        keeps its download while the visitor stays."""
        from m2l_l2m.data.text import tokenize

        started = time.perf_counter()
        if not self.generators:
            return GenerateAnswer("No language-to-motion checkpoint is loaded (start the demo with --l2m).")
        name = generator or self.default_generator
        if name not in self.generators:
            return GenerateAnswer(f"No generator named {name!r}; this page has: {', '.join(self.generators)}.")
        l2m, describer = self.generators[name], self.roundtrip[name]
        tokens = tokenize(sentence or "")
        if not tokens:
            return GenerateAnswer("Type a sentence first, e.g. “a person walks forward slowly”.")
        by_vector, unknown = l2m.word_reading(tokens)
        read_as = l2m.lexicon_reading(tokens)
        if set(tokens) <= set(unknown):
            return GenerateAnswer(f"None of the words are in the model's vocabulary ({', '.join(unknown)}); "
                                  "try one of the examples.", unknown)  # fmt: skip
        width = int(min(max(int(width), 1), MAX_WIDTH))
        ids = torch.tensor([l2m.vocab.encode(tokens)])
        lengths = torch.tensor([ids.shape[1]])
        settings = {"width": width, "seed": int(seed)}
        with torch.no_grad():
            if describer is not None:
                result, described = l2m.generate_and_describe(ids, lengths, describer, **settings)
                descriptions: list[str | None] = [d.text for d in described[0]]
            else:
                result, descriptions = l2m.generate(ids, lengths, **settings), [None] * width
        folder = self.store.new_folder("generate")
        try:
            motions, archive = self._write_motions(result, l2m, descriptions, folder)
        finally:
            self.store.finish(folder, visitor, keep=(ARCHIVE_NAME,))
        return GenerateAnswer(reading_message(by_vector, unknown, read_as), unknown, motions, archive,
                              time.perf_counter() - started, name, by_vector)  # fmt: skip

    def _write_motions(
        self, result: Any, l2m: Any, descriptions: list[str | None], folder: Path
    ) -> tuple[list[RankedMotion], Path]:
        """The ranked motions of one sentence as MMM files, GIFs and a zip in ``folder``."""
        from m2l_l2m.analysis.render import clip_from_mmm
        from m2l_l2m.data.mmm import write_mmm
        from m2l_l2m.decoding.generate import to_mmm, to_radians

        layout = l2m.layout
        motions, jobs = [], []
        for k in range(result.frames.shape[1]):
            frames = max(int(result.lengths[0, k]), 1)
            motion = to_mmm(to_radians(result.frames[0, k], frames, l2m.norm), layout)
            mmm = folder / f"rank{k + 1}_mmm.xml"
            write_mmm(motion, mmm)
            ranked = RankedMotion(k + 1, float(result.scores[0, k]), frames / 10, mmm.name,
                                  folder / f"rank{k + 1}.gif", descriptions[k])  # fmt: skip
            jobs.append((clip_from_mmm(motion, f"{k + 1}. log p {ranked.log_likelihood:.0f}"), ranked.animation))
            motions.append(ranked)
        self._render(jobs)
        archive = folder / ARCHIVE_NAME
        with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
            for m in motions:
                z.write(folder / m.mmm, m.mmm)
                (folder / m.mmm).unlink()  # only the zip is offered: 100 Hz XML is 3/5 of an answer's bytes
        return motions, archive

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
        self, upload: str | Path | None = None, corpus_id: str | None = None, width: int = 5, visitor: str | None = None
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
        folder = self.store.new_folder("describe")
        try:
            animation = render_animation([clip_from_mmm(item.motion, item.id)], folder / f"{item.id}.gif", fps=self.fps)
        finally:
            self.store.finish(folder, visitor)
        return DescribeAnswer("", item.id, [(d.text, d.log_prob) for d in ranked], Path(animation),
                              item.annotations if corpus_id else None, time.perf_counter() - started)  # fmt: skip

    def close(self, timeout: float = 1.0) -> None:
        """Stop the render workers now (a drawing in progress is dropped): SIGTERM, then SIGKILL for
        any still alive after ``timeout`` seconds."""
        if self._pool is None:
            return
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        for process in processes:
            process.terminate()
        deadline = time.monotonic() + timeout
        for process in processes:
            process.join(max(deadline - time.monotonic(), 0.0))
            if process.is_alive():
                process.kill()
                process.join(1.0)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = None


def _first_reader(generator: Any, describers: list[Any]) -> Any:
    """The first describer that reads what ``generator`` writes, or None."""
    from m2l_l2m.lit.l2m_module import check_readable

    for describer in describers:
        try:
            check_readable(generator.layout, describer.layout)
        except ValueError:
            continue
        return describer
    return None


def _end_with_parent(parent: int, poll_seconds: float = 0.5) -> None:
    """In a render worker: end it as soon as the demo process ``parent`` is gone (killed, crashed),
    so that no worker outlives the page."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_seconds)
        os._exit(0)

    threading.Thread(target=watch, name="end-with-parent", daemon=True).start()


def _warm_up() -> None:
    """Import the renderer in a worker (the first animation need not wait for matplotlib)."""
    import m2l_l2m.analysis.render  # noqa: F401


def _short(err: BaseException, limit: int = 300) -> str:
    text = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    return text if len(text) <= limit else text[: limit - 1] + "…"
