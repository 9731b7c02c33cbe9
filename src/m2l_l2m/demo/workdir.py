"""The demo's answer folders on disk, kept within a size and an age while the page runs.

Every answer (one generation, one description) gets its own folder under the work directory. After
each answer the store removes, oldest first, the folders older than the age limit and those beyond
the size limit. It never removes an answer that is still being computed nor the newest finished
one (its visitor's browser is fetching it), and beyond the size limit it keeps each visitor's
current download (the zip of MMM files, about 1 MB for five 7 s motions) until that visitor's
next answer, the end of their session or the age limit: what a visitor sees has been fetched by
their browser already, what they may still click on stays.
"""

from __future__ import annotations

import shutil
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from m2l_l2m.errors import UsageError

MB = 2**20


@dataclass
class _Answer:
    folder: Path
    created: float
    finished: bool = False
    keep: set[str] = field(default_factory=set)  # file names a visitor may still download
    trimmed: bool = False  # all but ``keep`` removed already


def folder_bytes(folder: Path) -> int:
    """Bytes of the regular files under ``folder`` (0 when it is gone)."""
    if not folder.exists():
        return 0
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


class AnswerStore:
    """Answer folders under ``root``, at most ``max_bytes`` and ``keep_seconds`` old.

    :param max_bytes: the size limit of all answers together (None: no limit).
    :param keep_seconds: the age after which an answer is removed (None: no limit).
    :param clock: seconds since some origin (tests pass a scripted one).
    """

    def __init__(
        self,
        root: str | Path,
        max_bytes: int | None = None,
        keep_seconds: float | None = None,
        clock=time.monotonic,  # noqa: ANN001
    ) -> None:
        if max_bytes is not None and max_bytes <= 0:
            raise UsageError(f"the work directory's size limit must be positive, got {max_bytes} bytes")
        if keep_seconds is not None and keep_seconds <= 0:
            raise UsageError(f"the answers' age limit must be positive, got {keep_seconds} s")
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.max_bytes, self.keep_seconds, self._clock = max_bytes, keep_seconds, clock
        self._answers: dict[Path, _Answer] = {}
        self._current: dict[str, Path] = {}  # visitor -> their current answer
        self._count = 0
        self._newest: Path | None = None
        self._lock = threading.Lock()
        self.removed = 0  # answers removed so far (whole or all but their download)
        self.largest_answer_bytes = 0
        self._adopt_earlier_answers()

    def _adopt_earlier_answers(self) -> None:
        """Answers left by an earlier page in the same directory count and age like new ones."""
        for folder in sorted(p for p in self.root.iterdir() if p.is_dir()):
            kind, _, number = folder.name.rpartition("_")
            if kind and number.isdigit():
                age = max(time.time() - folder.stat().st_mtime, 0.0)
                self._answers[folder] = _Answer(folder, self._clock() - age, finished=True)
                self._count = max(self._count, int(number))

    def new_folder(self, kind: str) -> Path:
        """A fresh folder for an answer of ``kind`` ("generate", "describe"); finish it with :meth:`finish`."""
        with self._lock:
            self._count += 1
            folder = self.root / f"{kind}_{self._count:05d}"
            folder.mkdir(parents=True, exist_ok=True)
            self._answers[folder] = _Answer(folder, self._clock())
            return folder

    def finish(self, folder: Path, visitor: str | None = None, keep: tuple[str, ...] = ()) -> list[Path]:
        """Mark an answer complete (``keep``: its files that ``visitor`` may download later), then prune.

        :returns: the folders removed by the pruning.
        """
        with self._lock:
            answer = self._answers.get(folder)
            if answer is not None:
                answer.finished, answer.keep = True, set(keep) if visitor is not None else set()
            if visitor is not None:
                previous = self._current.get(visitor)
                self._current[visitor] = folder
                if previous is not None and previous in self._answers:
                    self._answers[previous].keep = set()
            self._newest = folder
            self.largest_answer_bytes = max(self.largest_answer_bytes, folder_bytes(folder))
        return self.prune()

    def release(self, visitor: str) -> None:
        """The visitor left: their current download need not be kept any more."""
        with self._lock:
            folder = self._current.pop(visitor, None)
            if folder is not None and folder in self._answers:
                self._answers[folder].keep = set()

    def total_bytes(self) -> int:
        """Bytes of every file under the work directory."""
        return folder_bytes(self.root)

    def prune(self) -> list[Path]:
        """Remove, oldest first, answers past the age limit and beyond the size limit.

        Never touched: answers still being computed and the newest finished one; a visitor's current download
        stays when the rest of its answer goes.
        """
        removed: list[Path] = []
        with self._lock:
            now = self._clock()
            candidates = sorted(
                (a for a in self._answers.values() if a.finished and a.folder != self._newest), key=lambda a: a.created
            )
            total = self.total_bytes()
            for answer in candidates:
                too_old = self.keep_seconds is not None and now - answer.created > self.keep_seconds
                too_big = self.max_bytes is not None and total > self.max_bytes
                if not (too_old or too_big):
                    continue
                before = folder_bytes(answer.folder)
                if answer.keep and not too_old:  # a visitor's download outlives the size limit, not the age
                    if answer.trimmed:
                        continue
                    for path in answer.folder.iterdir():
                        if path.name not in answer.keep:
                            shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)
                    answer.trimmed = True
                    total -= before - folder_bytes(answer.folder)
                    removed.append(answer.folder)
                    continue
                shutil.rmtree(answer.folder, ignore_errors=True)
                del self._answers[answer.folder]
                total -= before
                removed.append(answer.folder)
            self.removed += len(removed)
        return removed
