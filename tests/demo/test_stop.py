"""Stopping ``m2l demo``: SIGTERM, Ctrl-C or SIGHUP ends the page and every process it started
within seconds, and its render workers end themselves when the page is killed outright."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

pytest.importorskip("gradio", reason="the demo extra (gradio) is not installed")
from m2l_l2m.perf.demo_load import alive, free_port, process_tree, start_page, stop_page  # noqa: E402

STOPPED_WITHIN_S = 5.0


def _start_page(smoke_run, l2m_run, tmp_path: Path) -> tuple[subprocess.Popen, set[int]]:
    """A running ``m2l demo`` (smoke checkpoints) once it answers on its port, and its children."""
    args = ["--m2l", str(smoke_run["run"]), "--l2m", str(l2m_run), "--workdir", str(tmp_path / "work")]
    page = start_page(args, free_port(), timeout=180)
    children = process_tree(page.pid) - {page.pid}
    assert len(children) >= 2, "the page should have started its two render workers"
    return page, children


def test_every_stop_signal_sets_the_pages_stop_and_the_handlers_come_back():
    from m2l_l2m.cli.demo_commands import _stop_signals

    before = signal.getsignal(signal.SIGINT)
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        with _stop_signals() as stop:
            assert not stop.is_set()
            signal.raise_signal(sig)
            assert stop.wait(1)
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.slow
def test_a_page_stopped_by_sigterm_leaves_no_process_behind(smoke_run, l2m_run, tmp_path: Path):
    """SIGTERM (a service manager's stop); Ctrl-C and SIGHUP take the same path (the test above)."""
    page, children = _start_page(smoke_run, l2m_run, tmp_path)
    seconds, left = stop_page(page, limit=STOPPED_WITHIN_S)
    page.wait(5)
    assert page.returncode == 0, page.stderr.read()[-2000:]
    assert left == [] and seconds is not None and set(alive(children)) == set()


@pytest.mark.slow  # a second page (8-17 s); the SIGTERM test above starts one in the default suite
def test_render_workers_end_themselves_when_the_page_is_killed(smoke_run, l2m_run, tmp_path: Path):
    page, children = _start_page(smoke_run, l2m_run, tmp_path)
    page.kill()  # SIGKILL: no chance to clean up
    page.wait(10)
    started = time.monotonic()
    while alive(children) and time.monotonic() - started < STOPPED_WITHIN_S:
        time.sleep(0.1)
    assert alive(children) == set()
