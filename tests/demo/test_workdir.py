"""The demo's answer store: size and age limits, what it never removes, and bad limits."""

from __future__ import annotations

from pathlib import Path

import pytest

from m2l_l2m.demo.workdir import AnswerStore, folder_bytes


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def answer(store: AnswerStore, kb: int, visitor: str | None = None, kind: str = "generate") -> Path:
    """One finished answer of ``kb`` kB: a 'picture' and a 1 kB 'zip'."""
    folder = store.new_folder(kind)
    (folder / "rank1.gif").write_bytes(b"g" * (kb - 1) * 1024)
    (folder / "motions.zip").write_bytes(b"z" * 1024)
    store.finish(folder, visitor, keep=("motions.zip",))
    return folder


def test_the_oldest_answers_go_first_beyond_the_size_limit(tmp_path: Path):
    clock = Clock()
    store = AnswerStore(tmp_path, max_bytes=25 * 1024, clock=clock)
    folders = []
    for _ in range(4):
        folders.append(answer(store, 10))
        clock.now += 1
    assert [f.exists() for f in folders] == [False, False, True, True]
    assert store.total_bytes() == 20 * 1024 and store.removed == 2
    assert [f.name for f in folders] == ["generate_00001", "generate_00002", "generate_00003", "generate_00004"]


def test_the_newest_and_unfinished_answers_are_never_removed(tmp_path: Path):
    store = AnswerStore(tmp_path, max_bytes=1024)
    busy = store.new_folder("generate")
    (busy / "rank1.gif").write_bytes(b"g" * 8 * 1024)
    newest = answer(store, 10)  # alone over the limit: kept, as is the one still being written
    assert busy.exists() and newest.exists() and store.total_bytes() == 18 * 1024
    store.finish(busy)  # now the newest: the other goes
    assert busy.exists() and not newest.exists()


def test_a_visitors_download_outlives_the_size_limit_until_their_next_answer(tmp_path: Path):
    clock = Clock()
    store = AnswerStore(tmp_path, max_bytes=12 * 1024, clock=clock)
    alice = answer(store, 10, visitor="alice")
    clock.now += 1
    bob = answer(store, 10, visitor="bob")
    assert sorted(p.name for p in alice.iterdir()) == ["motions.zip"]  # the picture went, the download stayed
    assert folder_bytes(alice) == 1024 and bob.exists()
    clock.now += 1
    answer(store, 10, visitor="alice")  # alice's next answer: her old download may go now
    assert not alice.exists()
    assert sorted(p.name for p in bob.iterdir()) == ["motions.zip"]
    store.release("bob")  # bob left the page
    clock.now += 1
    answer(store, 10)
    assert not bob.exists()


def test_answers_past_the_age_limit_go_even_a_visitors_download(tmp_path: Path):
    clock = Clock()
    store = AnswerStore(tmp_path, keep_seconds=60, clock=clock)
    old = answer(store, 4, visitor="alice")
    clock.now += 30
    middle = answer(store, 4, visitor="bob")
    clock.now += 40
    assert store.prune() == [old] and not old.exists() and middle.exists()
    clock.now += 100
    assert store.prune() == []  # the newest answer stays, however old
    assert middle.exists()


def test_answers_left_by_an_earlier_page_count_and_are_numbered_after(tmp_path: Path):
    earlier = tmp_path / "generate_00007"
    earlier.mkdir()
    (earlier / "rank1.gif").write_bytes(b"g" * 10 * 1024)
    (tmp_path / "notes.txt").write_text("not an answer")
    store = AnswerStore(tmp_path, max_bytes=12 * 1024)
    newest = answer(store, 10)
    assert newest.name == "generate_00008" and not earlier.exists() and (tmp_path / "notes.txt").exists()


@pytest.mark.parametrize("limits", [{"max_bytes": 0}, {"max_bytes": -5}, {"keep_seconds": 0}])
def test_limits_that_cannot_hold_are_refused(tmp_path: Path, limits):
    with pytest.raises(ValueError, match="must be positive"):
        AnswerStore(tmp_path, **limits)
