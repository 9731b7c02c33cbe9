"""A load test of ``m2l demo``: the page started as a user starts it, N clients calling ``/generate``
at once through ``gradio_client``, the page's memory and work directory measured after each answer,
then a SIGTERM and the time until none of its processes is left."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

SENTENCES = (
    "a person walks forward slowly",
    "someone waves with the right hand",
    "a person jumps forward",
    "the subject kicks with the left leg",
    "a man squats down",
    "a person turns around to the left",
)


@dataclass
class LoadReport:
    clients: int
    calls: int
    answered: int = 0
    refused: int = 0  # answered with the page's "busy" message
    failed: list[str] = field(default_factory=list)  # calls that raised, with the error
    seconds: float = 0.0
    bound_mb: float = 0.0
    workdir_max_mb: float = 0.0  # the largest size seen right after an answer
    workdir_end_mb: float = 0.0
    rss_mb: dict[int, float] = field(default_factory=dict)  # answers so far -> the page's memory (all processes)
    alive_after: bool = False
    stop_seconds: float | None = None  # from SIGTERM until no process of the page is left
    left_behind: list[int] = field(default_factory=list)
    page_said: list[str] = field(default_factory=list)  # the page's start-up lines: its models and limits

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def process_tree(pid: int) -> set[int]:
    """``pid`` and every living process below it (from /proc)."""
    parents: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parents.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = {pid}, [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                alive.add(pid)
        except OSError:
            pass
    return alive


def tree_rss_mb(pid: int) -> float:
    """Resident memory of ``pid`` and its descendants, MB."""
    total = 0
    for p in process_tree(pid):
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            pass
    return total / 1024


def _dir_mb(folder: Path) -> float:
    total = 0
    for path in folder.rglob("*"):
        with contextlib.suppress(OSError):  # removed while counted
            total += path.stat().st_size if path.is_file() else 0
    return total / 2**20


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_page(args: list[str], port: int, timeout: float = 300.0, log: Path | None = None) -> subprocess.Popen:
    """``m2l demo ARGS --port PORT`` once it accepts connections (its output to ``log`` if given)."""
    env = {**os.environ, "GRADIO_ANALYTICS_ENABLED": "False", "PYTHONUNBUFFERED": "1"}
    m2l = Path(sys.executable).parent / "m2l"
    out = log.open("w") if log is not None else subprocess.DEVNULL
    page = subprocess.Popen([str(m2l), "demo", *args, "--port", str(port)], stdout=out,
                            stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if page.poll() is not None:
            raise RuntimeError(f"m2l demo ended ({page.returncode}): {page.stderr.read()[-2000:]}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return page
        except OSError:
            time.sleep(0.5)
    page.kill()
    raise RuntimeError(f"m2l demo did not open port {port} within {timeout:.0f} s")


def stop_page(page: subprocess.Popen, limit: float = 30.0) -> tuple[float | None, list[int]]:
    """SIGTERM to the page: (seconds until none of its processes is left, or None; the ones still
    alive after ``limit`` seconds, which are then killed)."""
    processes = process_tree(page.pid)
    page.send_signal(signal.SIGTERM)
    stopped = time.perf_counter()
    while alive(processes) and time.perf_counter() - stopped < limit:
        time.sleep(0.05)
    left = alive(processes)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    return (None if left else round(time.perf_counter() - stopped, 2)), sorted(left)


def _answers(url: str) -> bool:
    """Whether the page at ``url`` answers one more generation."""
    from gradio_client import Client

    try:
        Client(url, verbose=False, download_files=False, analytics_enabled=False).predict(
            SENTENCES[0], 1, 0, api_name="/generate"
        )
    except Exception:  # noqa: BLE001 - any failure means it does not
        return False
    return True


def load_demo(
    page_args: list[str], workdir: Path, clients: int = 4, calls: int = 12, width: int = 5,
    bound_mb: float = 4.0, memory_at: tuple[int, ...] = (10, 100),
) -> LoadReport:  # fmt: skip
    """Start the page with ``page_args`` (checkpoints, limits), send ``calls`` generations from
    ``clients`` clients at once, then stop it with SIGTERM."""
    from gradio_client import Client

    port = free_port()
    workdir = Path(workdir)
    log = Path(tempfile.mkdtemp(prefix="m2l-demo-page-")) / "page.log"
    page = start_page([*page_args, "--workdir", str(workdir), "--max-workdir-mb", str(bound_mb)], port, log=log)
    report = LoadReport(clients, calls, bound_mb=bound_mb)
    report.page_said = log.read_text().splitlines()
    lock, done = threading.Lock(), [0]
    url = f"http://127.0.0.1:{port}/"

    downloads = Path(tempfile.mkdtemp(prefix="m2l-demo-clients-"))  # what the clients fetch, as a browser would

    def client_loop(index: int) -> None:
        client = Client(url, verbose=False, download_files=str(downloads), analytics_enabled=False)
        for k in range(index, calls, clients):
            try:
                message = client.predict(SENTENCES[k % len(SENTENCES)], width, k, api_name="/generate")[0]
            except Exception as err:  # noqa: BLE001 - every failure is reported, none stops the others
                with lock:
                    report.failed.append(f"call {k}: {type(err).__name__}: {err}"[:300])
                continue
            with lock:
                done[0] += 1
                if message.startswith("The page is busy"):
                    report.refused += 1
                else:
                    report.answered += 1
                report.workdir_max_mb = max(report.workdir_max_mb, _dir_mb(workdir))
                if done[0] in memory_at:
                    report.rss_mb[done[0]] = round(tree_rss_mb(page.pid), 1)

    started = time.perf_counter()
    threads = [threading.Thread(target=client_loop, args=(i,)) for i in range(clients)]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        report.seconds = round(time.perf_counter() - started, 1)
        report.rss_mb[done[0]] = round(tree_rss_mb(page.pid), 1)
        report.workdir_end_mb = round(_dir_mb(workdir), 2)
        report.workdir_max_mb = round(report.workdir_max_mb, 2)
        report.alive_after = _answers(url) and page.poll() is None
    finally:
        report.stop_seconds, report.left_behind = stop_page(page)
        shutil.rmtree(downloads, ignore_errors=True)
    return report


def print_load_report(report: LoadReport) -> None:
    r = report
    for line in r.page_said:
        print(f"page: {line}")
    print(f"{r.calls} calls from {r.clients} clients in {r.seconds} s: {r.answered} answered, {r.refused} refused "
          f"with a message, {len(r.failed)} failed")  # fmt: skip
    for failure in r.failed[:5]:
        print(f"  {failure}")
    print(f"work directory: at most {r.workdir_max_mb} MB after an answer, {r.workdir_end_mb} MB at the end "
          f"(bound {r.bound_mb:g} MB)")  # fmt: skip
    print("page memory (all its processes): " + ", ".join(f"{mb} MB after {n}" for n, mb in sorted(r.rss_mb.items())))
    print(f"alive after the load: {r.alive_after}")
    if r.left_behind:
        print(f"after SIGTERM: still running after 30 s: {r.left_behind}")
    else:
        print(f"after SIGTERM: no process of the page left after {r.stop_seconds:.2f} s")
