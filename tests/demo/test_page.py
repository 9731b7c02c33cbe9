"""The demo page: its two endpoints through gradio_client, and the page itself in headless Chromium."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from helpers import REAL_MMM

pytest.importorskip("gradio", reason="the demo extra (gradio) is not installed")
from gradio_client import Client, handle_file  # noqa: E402


@pytest.fixture(scope="module")
def client(demo_url: str) -> Client:
    return Client(demo_url, verbose=False)


def test_generate_endpoint_returns_ranked_motions_and_messages(client: Client):
    message, gallery, archive = client.predict("a person walks forward", 3, 0, api_name="/generate")
    assert message.startswith("3 motions in ") and len(gallery) == 3
    assert [item["caption"].split(".")[0] for item in gallery] == ["1", "2", "3"]
    assert all(Path(item["image"]["path"] if isinstance(item["image"], dict) else item["image"]).is_file()
               for item in gallery)  # fmt: skip
    assert archive and Path(archive).suffix == ".zip"
    message, gallery, _ = client.predict("", 3, 0, api_name="/generate")
    assert "Type a sentence" in message and gallery == []
    message, gallery, _ = client.predict("zorblat walks", 2, 0, api_name="/generate")
    assert "zorblat" in message and len(gallery) == 2


def test_describe_endpoint_survives_a_broken_file(client: Client, broken_mmm: Path):
    message, table, animation, _ = client.predict(handle_file(str(REAL_MMM)), None, 3, api_name="/describe")
    assert message.startswith("00001: 3 descriptions") and animation
    rows = table["data"] if isinstance(table, dict) else table
    assert [row[0] for row in rows] == [1, 2, 3]
    message, table, animation, _ = client.predict(handle_file(str(broken_mmm)), None, 3, api_name="/describe")
    assert message.startswith("Cannot read this motion") and animation is None
    message, table, _, _ = client.predict(handle_file(str(REAL_MMM)), None, 2, api_name="/describe")
    assert message.startswith("00001: 2 descriptions")


def _chromium() -> tuple[str, str] | None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@pytest.mark.slow
def test_the_page_in_a_real_browser_shows_ranked_motions(demo_url: str, tmp_path: Path):
    """Types a sentence, presses Generate, waits for the animations and saves a screenshot."""
    found = _chromium()
    if found is None:
        pytest.skip("headless Chromium not installed (apt-get install chromium chromium-driver; .ci/run does)")
    from demo_browser import screenshot_generate

    shot = screenshot_generate(demo_url, "a person walks forward", tmp_path / "generate.png", *found)
    assert shot.texts["message"].startswith("5 motions in ")
    assert shot.images == 5 and all(c.split(".")[0] in "12345" for c in shot.captions)
    assert shot.path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.seconds > 0
