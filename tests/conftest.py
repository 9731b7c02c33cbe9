"""Shared fixtures: small releases built from the real MMM files, a tiny synthetic corpus."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import REAL_MMM, write_record


@pytest.fixture
def real_release(tmp_path: Path) -> Path:
    """A two-record release made of the real 00001 motion (a second copy as 00003)."""
    folder = tmp_path / "release"
    write_record(folder, "00001", REAL_MMM, ["A person walks forward.", "Someone is walking  forwards slowly"])
    write_record(folder, "00003", REAL_MMM, ["a human walks"])
    return folder


@pytest.fixture(scope="session")
def tiny_release(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The ``tiny`` synthetic preset, generated once per test session."""
    from m2l_l2m.data.synthetic import generate_release

    return generate_release("tiny", 0, tmp_path_factory.mktemp("synthetic") / "tiny")
