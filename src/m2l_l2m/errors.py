"""The project's own errors: what the commands report in one line, without a traceback.

Each subclasses ``ValueError`` too, so code that caught ``ValueError`` keeps working; anything that
is not one of these (a shape bug, out of memory) reaches the user with its traceback.
"""

from __future__ import annotations


class M2LError(Exception):
    """An error in what the user gave (a file, a checkpoint, a setting), said in one line."""


class ConfigError(M2LError, ValueError):
    """A setting that cannot be used: an unknown key or a bad value, named as it is written
    (``model.generation.end must be one of ...``)."""


class UsageError(M2LError, ValueError):
    """A command's input that cannot be used (arguments that do not fit together, an empty folder)."""


class MissingExtraError(M2LError, ImportError):
    """An optional dependency that is not installed, with the command that installs it."""


class MissingToolError(M2LError, RuntimeError):
    """A program the command needs that is not installed (ffmpeg), with how to install it."""
