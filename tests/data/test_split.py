import pytest
from helpers import FIXTURES

from m2l_l2m.data.split import read_split_lists, split_by_motion

IDS = [f"{i:05d}" for i in range(1, 201)]


def test_split_fractions_disjoint_and_complete():
    s = split_by_motion(IDS, (0.8, 0.1, 0.1), seed=0)
    assert [len(s[k]) for k in ("train", "val", "test")] == [160, 20, 20]
    assert set(s["train"]) | set(s["val"]) | set(s["test"]) == set(IDS)
    assert not (set(s["train"]) & set(s["val"])) and not (set(s["train"]) & set(s["test"]))


def test_split_is_seeded_order_independent_and_stable():
    a = split_by_motion(IDS, seed=1)
    assert a == split_by_motion(list(reversed(IDS)), seed=1)
    assert a != split_by_motion(IDS, seed=2)
    fewer = split_by_motion(IDS[:-5], seed=1)
    moved = sum(len(set(a[k]) ^ set(fewer[k])) for k in a) - 5
    assert moved <= 10  # removing 5 motions moves only a handful of others


def test_small_corpus_gets_every_split_and_bad_fractions_fail():
    s = split_by_motion(IDS[:5])
    assert all(len(v) >= 1 for v in s.values())
    with pytest.raises(ValueError, match="summing to 1"):
        split_by_motion(IDS, (0.5, 0.1, 0.1))


def test_published_lists(tmp_path):
    for name, ids in {"train": ["00001", "00002"], "val": ["00003"], "test": ["00004"]}.items():
        (tmp_path / name).write_text("\n".join(ids) + "\n")
    assert read_split_lists(tmp_path)["train"] == ["00001", "00002"]
    (tmp_path / "test").write_text("00001\n")
    with pytest.raises(ValueError, match="00001 is listed in both train and test"):
        read_split_lists(tmp_path)
    with pytest.raises(FileNotFoundError, match="split list 'train' not found"):
        read_split_lists(tmp_path / "nothing")


def test_temos_split_reads():
    lists = read_split_lists(FIXTURES / "temos-kit-splits")
    assert [len(lists[k]) for k in ("train", "val", "test")] == [1784, 566, 587]
