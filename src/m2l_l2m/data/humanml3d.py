"""Read motions and captions in the HumanML3D layout (Guo et al., CVPR 2022), the way most
researchers hold KIT-ML.

A folder holds::

    new_joint_vecs/<id>.npy   [T, D] float32 motion features (D = 251 for KIT-ML, 263 for HumanML3D)
    texts/<id>.txt            one caption a line: ``text#word/POS word/POS ...#start#end``
    train.txt val.txt test.txt  one motion ID a line
    Mean.npy Std.npy          [D] the features' statistics (optional here)
    new_joints/<id>.npy       [T, J, 3] joint positions (not read)

A caption whose ``start#end`` is not ``0#0`` describes only the frames between ``start`` and
``end`` seconds; as in Guo's loader, each such span becomes a motion of its own, named
``<id>@<start>-<end>``, in its parent's split. Arrays are read with ``allow_pickle=False``: a file
that would need unpickling is refused, never loaded.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.kitml import OnError, SkippedRecord
from m2l_l2m.data.split import SPLITS
from m2l_l2m.errors import ConfigError

FEATURES_DIR, TEXTS_DIR = "new_joint_vecs", "texts"
MAX_ARRAY_BYTES = 256 * 2**20
MAX_TEXT_BYTES = 4 * 2**20
FRAME_RATES = {251: 12.5, 263: 20.0}
"""Frames per second by feature width: KIT-ML's 12.5 Hz, HumanML3D's 20 Hz."""


def is_humanml3d(path: str | Path) -> bool:
    """A folder with ``new_joint_vecs/`` and ``texts/``."""
    path = Path(path)
    return path.is_dir() and (path / FEATURES_DIR).is_dir() and (path / TEXTS_DIR).is_dir()


def frame_rate_of(width: int, frame_rate: float | None = None) -> float:
    """The layout's frame rate: ``frame_rate`` when given, else by width (:data:`FRAME_RATES`).

    :raises ValueError: for a width the layout does not name, without ``frame_rate``.
    """
    if frame_rate is not None:
        if not frame_rate > 0:
            raise ConfigError(f"data.frame_rate must be positive, got {frame_rate}")
        return float(frame_rate)
    if width not in FRAME_RATES:
        raise ConfigError(f"features of width {width} are neither KIT-ML's (251, 12.5 Hz) nor HumanML3D's "
                         "(263, 20 Hz): set data.frame_rate")  # fmt: skip
    return FRAME_RATES[width]


@dataclass(frozen=True)
class Caption:
    """One line of ``texts/<id>.txt``.

    :ivar text: the sentence.
    :ivar tokens: the ``word/POS`` tokens.
    :ivar start: seconds; with ``end``, 0 and 0 mean the whole motion.
    :ivar end: seconds.
    """

    text: str
    tokens: tuple[str, ...]
    start: float = 0.0
    end: float = 0.0

    @property
    def whole(self) -> bool:
        return self.start == 0.0 and self.end == 0.0

    def line(self) -> str:
        return f"{self.text}#{' '.join(self.tokens)}#{self.start:g}#{self.end:g}"


@dataclass
class HumanML3DRecord:
    """One motion (or one captioned span of a motion).

    :ivar id: the motion ID, ``<id>@<start>-<end>`` for a span.
    :ivar parent: the file's motion ID (the split lists name it).
    :ivar features: [T, D] float32.
    :ivar captions: the captions that describe these frames.
    :ivar file: the features file, as errors name it.
    """

    id: str
    parent: str
    features: np.ndarray
    captions: list[Caption]
    file: str

    @property
    def annotations(self) -> list[str]:
        return [c.text for c in self.captions]


def parse_caption(line: str, file: str, number: int) -> Caption:
    """One caption line; :raises DataFormatError: naming the file and line."""
    fields = line.rstrip("\n").split("#")
    if len(fields) != 4:
        raise DataFormatError(file, f"line {number}", f"expected text#tokens#start#end (4 fields), got {len(fields)}")
    text, tokens, start, end = fields
    try:
        a, b = float(start or 0.0), float(end or 0.0)
    except ValueError as err:
        raise DataFormatError(file, f"line {number}", f"start and end must be seconds, got {start!r}, {end!r}") from err
    if not (np.isfinite(a) and np.isfinite(b)) or a < 0 or (b != 0.0 and b <= a):
        raise DataFormatError(file, f"line {number}", f"bad time span {start}#{end}")
    if not text.strip():
        raise DataFormatError(file, f"line {number}", "empty caption")
    return Caption(text.strip(), tuple(tokens.split()), a, b)


def _read_bytes(path: Path, limit: int) -> bytes:
    try:
        size = path.stat().st_size
        if size > limit:
            raise DataFormatError(str(path), "", f"larger than the {limit // 2**20} MiB limit")
        return path.read_bytes()
    except OSError as err:
        raise DataFormatError(str(path), "", f"cannot be read ({type(err).__name__}: {err})") from err


def read_captions(path: Path) -> list[Caption]:
    """Every caption of a ``texts/<id>.txt``; :raises DataFormatError: on a bad file or line."""
    try:
        text = _read_bytes(path, MAX_TEXT_BYTES).decode("utf-8")
    except UnicodeDecodeError as err:
        raise DataFormatError(str(path), "", f"not UTF-8 text ({err})") from err
    return [parse_caption(line, str(path), n) for n, line in enumerate(text.splitlines(), 1) if line.strip()]


def read_array(path: Path, ndim: int | None = None, width: int | None = None) -> np.ndarray:
    """A ``.npy`` of numbers, never unpickled.

    :raises DataFormatError: for a file that is not such an array (an object array, a pickle), of
        another rank or width, or with a value that is not finite.
    """
    data = _read_bytes(path, MAX_ARRAY_BYTES)
    try:
        array = np.load(io.BytesIO(data), allow_pickle=False)
    except ValueError as err:
        raise DataFormatError(str(path), "", f"not a plain numeric .npy array ({err})") from err
    except (OSError, EOFError) as err:
        raise DataFormatError(str(path), "", f"not a .npy array ({err})") from err
    if not isinstance(array, np.ndarray) or array.dtype.kind not in "fiu":
        raise DataFormatError(str(path), "", f"expected numbers, got dtype {getattr(array, 'dtype', type(array))}")
    if ndim is not None and array.ndim != ndim:
        raise DataFormatError(str(path), "", f"expected {ndim} dimensions, got shape {list(array.shape)}")
    if width is not None and array.shape[-1] != width:
        raise DataFormatError(str(path), "", f"expected {width} columns like the other motions, got {array.shape[-1]}")
    if not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array.reshape(array.shape[0], -1)))[0] if array.ndim > 1 else [0]
        raise DataFormatError(str(path), f"frame {int(bad[0])}", "value is not finite")
    return array.astype(np.float32)


def motion_ids(path: str | Path) -> list[str]:
    """The IDs that have a features file, sorted."""
    return sorted(p.stem for p in (Path(path) / FEATURES_DIR).glob("*.npy"))


def feature_width(path: str | Path) -> int:
    """D of the folder: the width of its first readable features file.

    :raises DataFormatError: when the folder holds no features file.
    """
    ids = motion_ids(path)
    if not ids:
        raise DataFormatError(
            str(Path(path) / FEATURES_DIR), "", "a HumanML3D layout folder with no <id>.npy features file"
        )
    for motion_id in ids:
        try:
            return int(read_array(Path(path) / FEATURES_DIR / f"{motion_id}.npy", ndim=2).shape[1])
        except DataFormatError:
            continue
    raise DataFormatError(str(Path(path) / FEATURES_DIR), "", "no readable features file")


def _spans(
    motion_id: str, features: np.ndarray, captions: list[Caption], rate: float
) -> Iterator[tuple[str, np.ndarray, list[Caption]]]:
    whole = [c for c in captions if c.whole]
    if whole:
        yield motion_id, features, whole
    spans: dict[tuple[float, float], list[Caption]] = {}
    for c in captions:
        if not c.whole:
            spans.setdefault((c.start, c.end), []).append(c)
    for (start, end), group in sorted(spans.items()):
        clip = features[int(start * rate) : int(end * rate)]
        if len(clip):
            yield f"{motion_id}@{start:g}-{end:g}", clip, group


def iter_humanml3d(
    path: str | Path,
    on_error: OnError = "raise",
    skipped: list[SkippedRecord] | None = None,
    progress: Callable[[int, int], None] | None = None,
    frame_rate: float | None = None,
) -> Iterator[HumanML3DRecord]:
    """Yield the folder's motions (and captioned spans) in ID order.

    :param on_error: ``"raise"`` at the first bad file, or ``"skip"`` it into ``skipped``.
    :raises DataFormatError: for a bad file under ``"raise"``, and for a motion without its caption file.
    """
    if on_error not in ("raise", "skip"):
        raise ConfigError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
    root = Path(path)
    ids = motion_ids(root)
    width = feature_width(root) if ids else None
    rate = frame_rate_of(width, frame_rate) if width is not None else 0.0
    for done, motion_id in enumerate(ids, start=1):
        file = root / FEATURES_DIR / f"{motion_id}.npy"
        try:
            features = read_array(file, ndim=2, width=width)
            text_file = root / TEXTS_DIR / f"{motion_id}.txt"
            if not text_file.is_file():
                raise DataFormatError(str(text_file), f"record {motion_id}", "missing caption file for "
                                      f"{FEATURES_DIR}/{motion_id}.npy")  # fmt: skip
            captions = read_captions(text_file)
            records = [
                HumanML3DRecord(i, motion_id, f, t, str(file))
                for i, f, t in _spans(motion_id, features, captions, rate)
            ]
        except DataFormatError as err:
            if on_error == "raise":
                raise
            if skipped is not None:
                skipped.append(SkippedRecord(id=motion_id, file=err.file, reason=str(err)))
            records = []
        if progress is not None:
            progress(done, len(ids))
        yield from records


def read_statistics(path: str | Path, width: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean, std) from ``Mean.npy`` and ``Std.npy``, or None when the folder has neither.

    :raises DataFormatError: for one without the other, a bad array, or a standard deviation <= 0.
    """
    root = Path(path)
    files = [root / "Mean.npy", root / "Std.npy"]
    present = [f.is_file() for f in files]
    if not any(present):
        return None
    if not all(present):
        missing = files[present.index(False)]
        raise DataFormatError(str(missing), "", "Mean.npy and Std.npy come together; this one is missing")
    mean, std = (read_array(f, ndim=1, width=width) for f in files)
    if (std <= 0).any():
        raise DataFormatError(str(files[1]), f"column {int(np.argmax(std <= 0))}", "standard deviation <= 0")
    return mean, std


def read_splits(path: str | Path) -> dict[str, list[str]] | None:
    """``train.txt``, ``val.txt``, ``test.txt`` of the folder, or None when it has none of them."""
    from m2l_l2m.data.split import read_split_lists

    root = Path(path)
    if not any((root / f"{s}.txt").is_file() for s in SPLITS):
        return None
    return read_split_lists(root)


def fingerprint(path: str | Path) -> list[tuple[str, int, int]]:
    """(relative name, size, mtime in ns) of every file the reader reads, to key caches."""
    root = Path(path)
    files = [*sorted((root / FEATURES_DIR).glob("*.npy")), *sorted((root / TEXTS_DIR).glob("*.txt"))]
    files += [root / n for n in ("Mean.npy", "Std.npy", *(f"{s}.txt" for s in SPLITS)) if (root / n).is_file()]
    out = []
    for f in files:
        st = f.stat()
        out.append((str(f.relative_to(root)), st.st_size, st.st_mtime_ns))
    return out
