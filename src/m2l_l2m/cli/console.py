"""Terminal output shared by the ``m2l`` commands: rich progress bars and warnings on stderr."""

from __future__ import annotations

import sys


def progress(description: str):  # noqa: ANN201 - rich.progress.Progress, imported lazily
    """A transient progress bar on stderr: description, bar, done/total, time left."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn(description), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
        transient=True, console=console(stderr=True),
    )  # fmt: skip


def console(stderr: bool = False):  # noqa: ANN201 - rich.console.Console
    from rich.console import Console

    return Console(stderr=stderr)


def warn(message: str) -> None:
    """One line ``m2l: warning: ...`` on stderr."""
    print(f"m2l: warning: {message}", file=sys.stderr)


def interactive() -> bool:
    """Whether stderr is a terminal (progress bars only then)."""
    return sys.stderr.isatty()
