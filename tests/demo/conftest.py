"""The demo's fixtures: the smoke checkpoints behind one service and one running page per session."""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest

os.environ.setdefault("GRADIO_ANALYTICS_ENABLED", "False")
os.environ.setdefault("HF_HUB_DISABLE_TELEMETRY", "1")


@pytest.fixture(scope="session")
def demo_service(smoke_run, l2m_run, tmp_path_factory: pytest.TempPathFactory):
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.cli.demo_commands import corpus_of
    from m2l_l2m.demo.service import DemoService
    from m2l_l2m.lit.loading import load_module

    m2l = load_module(resolve_checkpoint_path(smoke_run["run"]), "m2l")
    l2m = load_module(resolve_checkpoint_path(l2m_run), "l2m")
    # 2 animation frames per second of motion: a fifth of the page's drawing, the same pictures otherwise
    return DemoService(l2m, m2l, workdir=tmp_path_factory.mktemp("demo"), corpus=corpus_of(m2l), fps=2.0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def demo_url(demo_service) -> str:
    """The page served on a free local port for the session."""
    pytest.importorskip("gradio", reason="the demo extra (gradio) is not installed")
    from m2l_l2m.demo.app import build_app
    from m2l_l2m.demo.service import MAX_UPLOAD_BYTES

    app = build_app(demo_service)
    port = _free_port()
    app.queue(default_concurrency_limit=1).launch(
        server_name="127.0.0.1", server_port=port, prevent_thread_lock=True, quiet=True,
        max_file_size=MAX_UPLOAD_BYTES, allowed_paths=[str(demo_service.workdir)],
    )  # fmt: skip
    yield f"http://127.0.0.1:{port}/"
    app.close()


@pytest.fixture
def broken_mmm(tmp_path: Path) -> Path:
    path = tmp_path / "broken_mmm.xml"
    path.write_text("<MMM><Motion name='x'><MotionFrames><MotionFrame>")
    return path
