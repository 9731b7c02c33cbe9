"""Read a KIT Motion-Language release from its extracted folder or straight from the zip.

A release is a flat set of files, four per motion ID: ``<id>_mmm.xml``, ``<id>_annotations.json``,
``<id>_meta.json`` and ``<id>_raw.c3d``. The C3D files are optional and never read. Inside a zip the
files usually sit under one top folder; any folder depth is accepted.
"""

from __future__ import annotations

import json
import re
import zipfile
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from m2l_l2m.data.errors import DataFormatError, MissingPartnerError
from m2l_l2m.data.mmm import MMMMotion, parse_mmm
from m2l_l2m.errors import ConfigError

OnError = Literal["raise", "skip"]
PART_SUFFIXES = {"mmm": "_mmm.xml", "annotations": "_annotations.json", "meta": "_meta.json"}
_PART_RE = re.compile(r"^(?P<id>\d+)_(?P<part>mmm\.xml|annotations\.json|meta\.json)$")


@dataclass
class Record:
    """One motion of a release with its annotations and meta data.

    :ivar id: the five-digit motion ID (``"00001"``).
    :ivar motion: the subject's motion.
    :ivar annotations: raw annotation strings, possibly empty.
    :ivar meta: the parsed ``<id>_meta.json``.
    :ivar mmm_file: where the motion was read from, as errors name it.
    """

    id: str
    motion: MMMMotion
    annotations: list[str]
    meta: dict[str, Any]
    mmm_file: str = ""


@dataclass
class SkippedRecord:
    """A record that ``on_error="skip"`` passed over."""

    id: str
    file: str
    reason: str


@dataclass
class Release:
    """The readable records of a release, and what was skipped."""

    records: list[Record]
    skipped: list[SkippedRecord] = field(default_factory=list)


MAX_FILE_BYTES = {"mmm": 512 * 2**20, "json": 16 * 2**20}
"""Size limits of one file (the longest KIT-ML motion is a few MB, its JSON files a few kB); a larger
file is refused before it is read, a zip member by its declared size and while inflating."""


def _limit_for(name: str) -> int:
    return MAX_FILE_BYTES["json"] if name.endswith(".json") else MAX_FILE_BYTES["mmm"]


def _unsafe_member(name: str) -> bool:
    """A zip member name that would leave the extraction folder (absolute, a drive, or ``..``)."""
    parts = name.replace("\\", "/").split("/")
    return name.startswith(("/", "\\")) or (len(name) > 1 and name[1] == ":") or ".." in parts


class ReleaseSource:
    """Byte access to the files of a release, a folder or a zip, by base name.

    Nothing is ever extracted to disk. A zip member with an unsafe name (absolute or with ``..``),
    two members with the same base name, or a file over :data:`MAX_FILE_BYTES` make the record that
    owns the name unreadable (a :class:`DataFormatError` naming it), not the release.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"KIT-ML release not found: {self.path}")
        self._zip: zipfile.ZipFile | None = None
        self._members: dict[str, str] = {}
        self._problems: dict[str, str] = {}
        if self.path.is_dir():
            names = [p.name for p in self.path.iterdir() if p.is_file()]
            self._members = {n: n for n in names}
        elif zipfile.is_zipfile(self.path):
            try:
                self._zip = zipfile.ZipFile(self.path)
                infos = self._zip.infolist()
            except (zipfile.BadZipFile, OSError, ValueError, EOFError) as err:
                raise DataFormatError(str(self.path), "", f"damaged zip file ({err})") from err
            for info in infos:
                if info.is_dir():
                    continue
                base = info.filename.replace("\\", "/").rsplit("/", 1)[-1]
                if _unsafe_member(info.filename):
                    self._problems[base] = f"unsafe member name {info.filename!r} (absolute or with '..')"
                elif base in self._members:
                    self._problems[base] = f"two members named {base}: {self._members[base]!r} and {info.filename!r}"
                elif info.file_size > _limit_for(base):
                    self._problems[base] = (f"{info.file_size / 2**20:.0f} MiB uncompressed, over the "
                                            f"{_limit_for(base) // 2**20} MiB limit")  # fmt: skip
                self._members.setdefault(base, info.filename)
        else:
            raise DataFormatError(str(self.path), "", "neither a folder nor a zip file")

    def describe(self, name: str) -> str:
        """How errors name a file: the path, or ``archive.zip!member``."""
        if self._zip is not None:
            return f"{self.path}!{self._members.get(name, name)}"
        return str(self.path / name)

    def read(self, name: str) -> bytes:
        """The bytes of one file, by base name.

        :raises DataFormatError: for an unsafe, duplicated, oversized or undecompressable member.
        """
        if name in self._problems:
            raise DataFormatError(self.describe(name), "", self._problems[name])
        member, limit = self._members[name], _limit_for(name)
        try:
            if self._zip is not None:
                with self._zip.open(member) as f:
                    data = f.read(limit + 1)  # inflating stops at the limit: no zip bomb fills memory
            else:
                file = self.path / member
                if file.stat().st_size > limit:
                    raise DataFormatError(self.describe(name), "", f"larger than the {limit // 2**20} MiB limit")
                data = file.read_bytes()
        except (zipfile.BadZipFile, OSError, EOFError, ValueError, zlib.error) as err:
            if isinstance(err, DataFormatError):
                raise
            raise DataFormatError(self.describe(name), "", f"cannot be read ({type(err).__name__}: {err})") from err
        if len(data) > limit:
            raise DataFormatError(self.describe(name), "", f"larger than the {limit // 2**20} MiB limit")
        return data

    def parts_by_id(self) -> dict[str, set[str]]:
        """Motion ID -> the parts present (``"mmm"``, ``"annotations"``, ``"meta"``)."""
        parts: dict[str, set[str]] = {}
        for name in self._members:
            match = _PART_RE.match(name)
            if match:
                part = match["part"].split(".")[0]
                parts.setdefault(match["id"], set()).add(part)
        return parts

    def fingerprint(self) -> list[tuple[str, int, int]]:
        """(name, size, mtime in ns) of the source, to key caches: one entry for a zip, one per file."""
        if self._zip is not None:
            st = self.path.stat()
            return [(self.path.name, st.st_size, st.st_mtime_ns)]
        out = []
        for name in sorted(self._members):
            if _PART_RE.match(name):
                st = (self.path / name).stat()
                out.append((name, st.st_size, st.st_mtime_ns))
        return out

    def close(self) -> None:
        if self._zip is not None:
            self._zip.close()

    def __enter__(self) -> ReleaseSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_record(source: ReleaseSource, motion_id: str, parts: set[str] | None = None) -> Record:
    """Read and check one record.

    :raises MissingPartnerError: when one of its three files is absent.
    :raises DataFormatError: naming the file and field for any malformed content.
    """
    parts = parts if parts is not None else source.parts_by_id().get(motion_id, set())
    for part, suffix in PART_SUFFIXES.items():
        if part not in parts:
            present = sorted(motion_id + PART_SUFFIXES[p] for p in parts)
            raise MissingPartnerError(
                source.describe(motion_id + suffix),
                f"record {motion_id}",
                f"missing partner file {motion_id + suffix} (found {', '.join(present) or 'nothing'})",
            )
    annotations_name = motion_id + PART_SUFFIXES["annotations"]
    meta_name = motion_id + PART_SUFFIXES["meta"]
    annotations = _read_json(source, annotations_name)
    if not isinstance(annotations, list):
        raise DataFormatError(
            source.describe(annotations_name),
            "",
            f"expected a list of strings, got {type(annotations).__name__}",
        )
    for i, text in enumerate(annotations):
        if not isinstance(text, str):
            raise DataFormatError(
                source.describe(annotations_name),
                f"item {i}",
                f"expected a string, got {type(text).__name__}",
            )
    meta = _read_json(source, meta_name)
    if not isinstance(meta, dict):
        raise DataFormatError(source.describe(meta_name), "", f"expected an object, got {type(meta).__name__}")
    declared = meta.get("nb_annotations")
    if declared is not None and declared != len(annotations):
        raise DataFormatError(
            source.describe(meta_name),
            "nb_annotations",
            f"says {declared} but {annotations_name} holds {len(annotations)}",
        )
    mmm_name = motion_id + PART_SUFFIXES["mmm"]
    mmm_file = source.describe(mmm_name)
    motion = parse_mmm(source.read(mmm_name), source=mmm_file)
    return Record(id=motion_id, motion=motion, annotations=annotations, meta=meta, mmm_file=mmm_file)


def _read_json(source: ReleaseSource, name: str) -> Any:
    try:
        return json.loads(source.read(name).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DataFormatError(source.describe(name), "", f"not valid JSON ({err})") from err
    except RecursionError as err:
        raise DataFormatError(source.describe(name), "", "not valid JSON (nested too deeply)") from err


def iter_release(
    path: str | Path,
    on_error: OnError = "raise",
    ids: Sequence[str] | None = None,
    skipped: list[SkippedRecord] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Iterator[Record]:
    """Yield the records of a release one at a time, in ID order (memory stays bounded).

    :param on_error: ``"raise"`` stops at the first bad record; ``"skip"`` appends it to ``skipped``
        and goes on.
    :param ids: read only these IDs (all by default).
    :param progress: called with (records done, records in all) after each record.
    """
    if on_error not in ("raise", "skip"):
        raise ConfigError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
    with ReleaseSource(path) as source:
        parts_by_id = source.parts_by_id()
        wanted = sorted(parts_by_id) if ids is None else sorted(set(ids) & set(parts_by_id))
        for done, motion_id in enumerate(wanted, start=1):
            try:
                record = read_record(source, motion_id, parts_by_id[motion_id])
            except DataFormatError as err:
                if on_error == "raise":
                    raise
                if skipped is not None:
                    skipped.append(SkippedRecord(id=motion_id, file=err.file, reason=str(err)))
                record = None
            if progress is not None:
                progress(done, len(wanted))
            if record is not None:
                yield record


def read_release(path: str | Path, on_error: OnError = "raise", ids: Sequence[str] | None = None) -> Release:
    """All records of a release in memory (see :func:`iter_release`)."""
    skipped: list[SkippedRecord] = []
    records = list(iter_release(path, on_error=on_error, ids=ids, skipped=skipped))
    return Release(records=records, skipped=skipped)
