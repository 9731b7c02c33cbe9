"""The page under load (loopback, smoke checkpoints): clients at once are all answered or told the
page is busy, the server stays up, and the work directory stays within its bound."""

from __future__ import annotations

import threading

import pytest

pytest.importorskip("gradio", reason="the demo extra (gradio) is not installed")
from gradio_client import Client  # noqa: E402

from m2l_l2m.perf.demo_load import free_port  # noqa: E402

BOUND_MB = 0.05  # a smoke answer of two motions is tens of kB: the bound is met by removing answers


@pytest.fixture(scope="module")
def bounded_page(smoke_run, l2m_run, tmp_path_factory: pytest.TempPathFactory):
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.demo.app import build_app
    from m2l_l2m.demo.queue import Admission
    from m2l_l2m.demo.service import DemoService
    from m2l_l2m.lit.loading import load_module

    m2l = load_module(resolve_checkpoint_path(smoke_run["run"]), "m2l")
    l2m = load_module(resolve_checkpoint_path(l2m_run), "l2m")
    service = DemoService(l2m, m2l, workdir=tmp_path_factory.mktemp("bounded"), fps=2.0, max_workdir_mb=BOUND_MB)
    admission = Admission(concurrency=1, max_wait_seconds=120)
    app = build_app(service, admission)
    port = free_port()
    app.queue(default_concurrency_limit=None).launch(server_name="127.0.0.1", server_port=port,
                                                     prevent_thread_lock=True, quiet=True,
                                                     allowed_paths=[str(service.workdir)])  # fmt: skip
    yield f"http://127.0.0.1:{port}/", service, admission
    app.close()
    service.close()


def _calls_at_once(url: str, clients: int, calls_each: int) -> tuple[list[str], list[BaseException]]:
    """Every client's messages (the first output of /generate), and what any call raised."""
    messages, errors, lock = [], [], threading.Lock()

    def client_loop(index: int) -> None:
        client = Client(url, verbose=False, download_files=False, analytics_enabled=False)
        for k in range(calls_each):
            try:
                message = client.predict("a person walks forward", 2, index * 10 + k, api_name="/generate")[0]
            except Exception as err:  # noqa: BLE001 - counted, and the test fails on it
                with lock:
                    errors.append(err)
                continue
            with lock:
                messages.append(message)

    threads = [threading.Thread(target=client_loop, args=(i,)) for i in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    return messages, errors


@pytest.mark.slow
def test_twelve_calls_from_four_clients_are_answered_within_the_bound(bounded_page):
    url, service, admission = bounded_page
    messages, errors = _calls_at_once(url, clients=4, calls_each=3)
    assert errors == [] and len(messages) == 12
    assert all(m.startswith("2 motions in ") for m in messages), messages
    store = service.store
    assert store.removed > 0  # the bound was reached, and kept by removing answers
    assert store.total_bytes() <= BOUND_MB * 2**20 + store.largest_answer_bytes
    again = Client(url, verbose=False, download_files=False).predict("a man squats", 1, 0, api_name="/generate")
    assert again[0].startswith("1 motion in ")  # the server is alive after


@pytest.mark.slow
def test_calls_that_would_wait_too_long_are_told_so_and_the_page_stays_up(bounded_page):
    url, _, admission = bounded_page
    admission.max_wait_seconds = 0.01  # shorter than any answer: whoever finds the page busy is refused
    try:
        messages, errors = _calls_at_once(url, clients=4, calls_each=2)
    finally:
        admission.max_wait_seconds = 120
    assert errors == [] and len(messages) == 8
    answered = [m for m in messages if m.startswith("2 motions in ")]
    refused = [m for m in messages if m.startswith("The page is busy")]
    assert len(answered) + len(refused) == 8 and answered and refused
    assert "try again" in refused[0]
    assert Client(url, verbose=False, download_files=False).predict("a man squats", 1, 0, api_name="/generate")[0]
