"""Errors raised on bad input: each names the file, the place in it and what is wrong."""

from __future__ import annotations

from m2l_l2m.errors import M2LError


class DataFormatError(M2LError, ValueError):
    """A data file that cannot be used.

    :param file: the file (a path, or ``archive.zip!member`` inside a zip).
    :param where: the record, frame or field inside the file (empty when the whole file is meant).
    :param problem: what is wrong, in words.
    """

    def __init__(self, file: str, where: str, problem: str) -> None:
        self.file = str(file)
        self.where = where
        self.problem = problem
        location = f"{self.file}: {where}" if where else self.file
        super().__init__(f"{location}: {problem}")


class MissingPartnerError(DataFormatError):
    """One of a record's three files (``_mmm.xml``, ``_annotations.json``, ``_meta.json``) is absent."""
