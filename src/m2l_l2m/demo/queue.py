"""The demo's line of visitors: at most ``concurrency`` answers computed at once, first come first
served, each waiting visitor told their place and an estimate, and a call that would wait longer
than a limit refused with a message instead of hanging."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TypeVar

from m2l_l2m.errors import UsageError

T = TypeVar("T")


@dataclass(frozen=True)
class Waiting:
    """A visitor still in line: ``ahead`` answers before theirs, about ``seconds`` to wait (None: unknown yet)."""

    ahead: int
    seconds: float | None

    @property
    def message(self) -> str:
        about = f", about {self.seconds:.0f} s" if self.seconds is not None else ""
        return f"Waiting in line: {self.ahead} answer{'s' if self.ahead != 1 else ''} before yours{about}."


@dataclass(frozen=True)
class Refused:
    """A call that would have waited longer than the page's limit."""

    message: str


class Admission:
    """First come, first served admission of at most ``concurrency`` answers at once.

    :param max_wait_seconds: a call whose estimated or actual wait is longer is refused.
    :param clock: seconds since some origin (tests pass a scripted one).
    """

    def __init__(self, concurrency: int = 1, max_wait_seconds: float = 120.0, clock=time.monotonic) -> None:  # noqa: ANN001
        if concurrency < 1:
            raise UsageError(f"the demo computes at least one answer at a time, got concurrency={concurrency}")
        if max_wait_seconds <= 0:
            raise UsageError(f"the longest wait must be positive, got {max_wait_seconds} s")
        self.concurrency, self.max_wait_seconds, self._clock = concurrency, max_wait_seconds, clock
        self._changed = threading.Condition()
        self._line: list[int] = []  # tickets waiting, in order of arrival
        self._running: set[int] = set()
        self._tickets = itertools.count()
        self._mean_seconds: float | None = None  # running mean of an answer's time
        self.answered = self.refused = 0

    def estimate(self, ahead: int) -> float | None:
        """Seconds until a call with ``ahead`` answers before it (running or waiting) starts; None
        while no answer has been timed yet."""
        if ahead < self.concurrency:
            return 0.0
        if self._mean_seconds is None:
            return None
        return math.ceil((ahead - self.concurrency + 1) / self.concurrency) * self._mean_seconds

    def run(self, work: Callable[[], T], poll_seconds: float = 1.0) -> Iterator[Waiting | Refused | T]:
        """Wait for a turn, telling the visitor where they stand every ``poll_seconds``, then yield
        ``work()``; or yield :class:`Refused` when the wait is, or would be, too long."""
        with self._changed:  # never yield while holding the lock: the next step may run in another thread
            ticket = next(self._tickets)
            ahead = len(self._line) + len(self._running)
            expected = self.estimate(ahead)
            refusal = None
            if expected is not None and expected > self.max_wait_seconds:
                self.refused += 1
                refusal = self._refusal(ahead, expected)
            else:
                self._line.append(ticket)
                arrived = self._clock()
        if refusal is not None:
            yield refusal
            return
        try:
            while True:
                with self._changed:
                    if self._line[0] == ticket and len(self._running) < self.concurrency:
                        self._line.pop(0)
                        self._running.add(ticket)
                        break
                    waited = self._clock() - arrived
                    ahead = self._line.index(ticket) + len(self._running)
                    if waited > self.max_wait_seconds:
                        self._line.remove(ticket)
                        self.refused += 1
                        self._changed.notify_all()
                        refusal = self._refusal(ahead, self.estimate(ahead))
                    else:
                        refusal = None
                        status = Waiting(ahead, self.estimate(ahead))
                if refusal is not None:
                    yield refusal
                    return
                yield status
                with self._changed:
                    self._changed.wait(poll_seconds)
            started = self._clock()
            try:
                result = work()
            finally:
                self._done(ticket, self._clock() - started)
            yield result  # the turn is over already: the next visitor need not wait for this one's reader
        finally:
            with self._changed:
                if ticket in self._line:  # the visitor went away while waiting
                    self._line.remove(ticket)
                self._running.discard(ticket)
                self._changed.notify_all()

    def _done(self, ticket: int, seconds: float) -> None:
        """End a turn that took ``seconds``: the running mean learns it, the next in line goes."""
        with self._changed:
            self.answered += 1
            n = min(self.answered, 10)  # a mean over about the last ten answers
            mean = self._mean_seconds
            self._mean_seconds = seconds if mean is None else mean + (seconds - mean) / n
            self._running.discard(ticket)
            self._changed.notify_all()

    def _refusal(self, ahead: int, seconds: float | None) -> Refused:
        about = f" (about {seconds:.0f} s)" if seconds is not None else ""
        limit = f"{self.max_wait_seconds:.0f} s"
        return Refused(
            f"The page is busy: {ahead} answers are before yours{about}, longer than the {limit} this page "
            "lets a visitor wait. Please try again in a minute."
        )
