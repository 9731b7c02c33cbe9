"""The demo's line of visitors: first come first served, each told their place, long waits refused."""

from __future__ import annotations

import threading

import pytest

from m2l_l2m.demo.queue import Admission, Refused, Waiting


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_one_visitor_is_answered_at_once():
    admission = Admission()
    assert list(admission.run(lambda: "answer")) == ["answer"]
    assert admission.answered == 1 and admission.refused == 0


def test_visitors_wait_in_order_and_are_told_their_place():
    admission = Admission(concurrency=1, max_wait_seconds=60)
    release, started = threading.Event(), threading.Event()

    def slow() -> str:
        started.set()
        release.wait(10)
        return "first"

    first = threading.Thread(target=lambda: list(admission.run(slow)))
    first.start()
    started.wait(5)
    second = admission.run(lambda: "second", poll_seconds=0.01)
    third = admission.run(lambda: "third", poll_seconds=0.01)
    assert next(second) == Waiting(ahead=1, seconds=None)  # nothing timed yet: no estimate
    assert next(third) == Waiting(ahead=2, seconds=None)
    release.set()
    first.join(5)
    results = [step for step in second if not isinstance(step, Waiting)]
    assert results == ["second"]
    assert [step for step in third if not isinstance(step, Waiting)] == ["third"]
    assert admission.answered == 3


def test_the_estimate_is_the_answers_ahead_times_the_mean_answer():
    clock = Clock()
    admission = Admission(concurrency=2, max_wait_seconds=100, clock=clock)

    def takes(seconds: float):  # noqa: ANN202
        def work() -> str:
            clock.now += seconds
            return "done"

        return work

    list(admission.run(takes(4.0)))
    list(admission.run(takes(6.0)))
    assert admission.estimate(0) == 0.0 and admission.estimate(1) == 0.0  # a free slot
    assert admission.estimate(2) == 5.0 and admission.estimate(3) == 5.0 and admission.estimate(4) == 10.0
    assert Waiting(3, 5.0).message == "Waiting in line: 3 answers before yours, about 5 s."


def test_a_call_that_would_wait_too_long_is_refused_with_a_message():
    clock = Clock()
    admission = Admission(concurrency=1, max_wait_seconds=10, clock=clock)

    def twelve_seconds() -> str:
        clock.now += 12
        return "done"

    list(admission.run(twelve_seconds))
    hold, started = threading.Event(), threading.Event()
    busy = threading.Thread(target=lambda: list(admission.run(lambda: started.set() or hold.wait(10))))
    busy.start()
    started.wait(5)
    refusing = admission.run(lambda: "never")  # one answer ahead, about 12 s: over the limit
    shown: list = []
    reader = threading.Thread(target=lambda: shown.append(next(refusing)))  # the page reads it in a worker thread
    reader.start()
    reader.join(5)
    assert isinstance(shown[0], Refused)
    assert "busy" in shown[0].message and "12 s" in shown[0].message and "10 s" in shown[0].message
    hold.set()  # while the refusal is still open, the busy answer can finish: no lock is held
    busy.join(5)
    assert not busy.is_alive()
    assert list(refusing) == [] and admission.refused == 1
    assert list(admission.run(lambda: "next")) == ["next"]


def test_a_wait_that_grows_past_the_limit_ends_with_a_message():
    clock = Clock()
    admission = Admission(concurrency=1, max_wait_seconds=10, clock=clock)
    hold, started = threading.Event(), threading.Event()
    busy = threading.Thread(target=lambda: list(admission.run(lambda: started.set() or hold.wait(10))))
    busy.start()
    started.wait(5)
    waiting = admission.run(lambda: "never", poll_seconds=0.01)
    assert isinstance(next(waiting), Waiting)
    clock.now += 11
    steps = list(waiting)
    assert isinstance(steps[-1], Refused) and "busy" in steps[-1].message
    hold.set()
    busy.join(5)


def test_a_visitor_who_leaves_the_line_frees_their_place():
    admission = Admission(concurrency=1)
    hold, started = threading.Event(), threading.Event()
    busy = threading.Thread(target=lambda: list(admission.run(lambda: started.set() or hold.wait(10))))
    busy.start()
    started.wait(5)
    leaver = admission.run(lambda: "never", poll_seconds=0.01)
    assert next(leaver) == Waiting(1, None)
    leaver.close()  # the page closed the call
    stayer = admission.run(lambda: "stayer", poll_seconds=0.01)
    assert next(stayer) == Waiting(1, None)  # not 2: the leaver is gone
    hold.set()
    busy.join(5)
    assert [s for s in stayer if not isinstance(s, Waiting)] == ["stayer"]


@pytest.mark.parametrize(("concurrency", "wait", "match"), [(0, 10, "at least one"), (1, 0, "must be positive")])
def test_bad_settings_are_refused(concurrency: int, wait: float, match: str):
    with pytest.raises(ValueError, match=match):
        Admission(concurrency, wait)
