from pathlib import Path

import numpy as np
import pytest
import torch
from helpers import MMM_40_JOINTS, write_record

from m2l_l2m.data import corpus as corpus_module
from m2l_l2m.data.corpus import CorpusConfig, build_corpus, prepare_corpus
from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.kitml import read_release
from m2l_l2m.data.motion import NormStats


@pytest.mark.slow
def test_filter_drops_long_and_unannotated_motions(tiny_release: Path):
    corpus = build_corpus(CorpusConfig(str(tiny_release)))
    records = {r.id: r for r in read_release(tiny_release).records}
    expected = sorted(i for i, r in records.items() if r.motion.duration < 30 and r.annotations)
    assert corpus.motion_ids == expected
    assert len(expected) < len(records)
    assert corpus.stats["after"]["motions"] == len(expected)
    assert corpus.stats["before"]["motions"] == len(records)


def test_no_motion_in_two_splits_and_every_motion_in_one(tiny_release: Path):
    corpus = build_corpus(CorpusConfig(str(tiny_release)))
    sets = [set(corpus.splits[s]) for s in ("train", "val", "test")]
    assert not (sets[0] & sets[1]) and not (sets[0] & sets[2]) and not (sets[1] & sets[2])
    assert set().union(*sets) == set(range(len(corpus.motion_ids)))
    assert len(sets[0]) == pytest.approx(0.8 * len(corpus.motion_ids), abs=1)


def test_normalisation_statistics_come_from_the_training_split_only(tiny_release: Path):
    corpus = build_corpus(CorpusConfig(str(tiny_release)))
    records = {r.id: r for r in read_release(tiny_release).records}
    train_raw = [records[i].motion.select_joints() for i in corpus.split_ids("train")]
    expected = NormStats.fit(train_raw)
    np.testing.assert_allclose(corpus.norm.mean, expected.mean, rtol=1e-6)
    np.testing.assert_allclose(corpus.norm.std, expected.std, rtol=1e-6)
    all_raw = NormStats.fit([records[i].motion.select_joints() for i in corpus.motion_ids])
    assert not np.allclose(all_raw.mean, corpus.norm.mean)
    # the stored joints are z-scores under the training statistics
    first = corpus.motion_ids[0]
    np.testing.assert_allclose(
        corpus.joints[0].numpy(), expected.normalize(records[first].motion.select_joints()), atol=1e-5
    )


def test_vocabulary_comes_from_the_training_split_only(tiny_release: Path):
    corpus = build_corpus(CorpusConfig(str(tiny_release)))
    train_words = {w for i in corpus.splits["train"] for a in corpus.annotations[i] for w in a.split()}
    assert set(corpus.vocab.words[4:]) == train_words


def test_published_split_lists_are_used_and_unlisted_motions_counted(real_release: Path, tmp_path: Path):
    lists = tmp_path / "lists"
    lists.mkdir()
    (lists / "train").write_text("00001\n")
    (lists / "val").write_text("")
    (lists / "test").write_text("09999\n")
    corpus = build_corpus(CorpusConfig(str(real_release), split_ids=str(lists)))
    assert corpus.split_ids("train") == ["00001"]
    assert corpus.split_ids("test") == []
    assert corpus.dropped_by_split_lists == 1  # 00003 is in no list


def test_cache_is_written_and_reused(tiny_release: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    config = CorpusConfig(str(tiny_release))
    first = prepare_corpus(config, tmp_path / "cache")
    assert len(list((tmp_path / "cache").glob("corpus-*.pt"))) == 1

    def fail(*args, **kwargs):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(corpus_module, "build_corpus", fail)
    second = prepare_corpus(config, tmp_path / "cache")
    assert second.motion_ids == first.motion_ids and second.vocab == first.vocab
    assert all((a == b).all() for a, b in zip(first.joints, second.joints))
    assert second.splits == first.splits and second.stats == first.stats
    with pytest.raises(AssertionError, match="cache was not used"):  # another config, another key
        prepare_corpus(CorpusConfig(str(tiny_release), split_seed=1), tmp_path / "cache")


@pytest.mark.parametrize("damage", ["truncate", "flip", "no_checksum"])
def test_a_damaged_cache_is_rebuilt_with_a_warning_never_loaded(tiny_release: Path, tmp_path: Path, damage: str,
                                                                   caplog: pytest.LogCaptureFixture):  # fmt: skip
    config = CorpusConfig(str(tiny_release))
    first = prepare_corpus(config, tmp_path / "cache")
    (cached,) = (tmp_path / "cache").glob("corpus-*.pt")
    data = cached.read_bytes()
    if damage == "truncate":
        cached.write_bytes(data[: len(data) // 2])
    elif damage == "flip":  # a flipped byte in the middle of the tensor data: torch would load it
        middle = len(data) // 2
        cached.write_bytes(data[:middle] + bytes([data[middle] ^ 0xFF]) + data[middle + 1 :])
    else:
        (cached.parent / (cached.name + ".sha256")).unlink()
    with caplog.at_level("WARNING"):
        second = prepare_corpus(config, tmp_path / "cache")
    assert "cannot be used" in caplog.text and "rebuilding" in caplog.text
    assert second.motion_ids == first.motion_ids
    assert all(torch.equal(a, b) for a, b in zip(first.joints, second.joints))
    assert cached.read_bytes() == data  # rewritten whole
    caplog.clear()
    prepare_corpus(config, tmp_path / "cache")
    assert "rebuilding" not in caplog.text


def test_motion_lacking_joints_raises_or_is_skipped(real_release: Path):
    write_record(real_release, "00005", MMM_40_JOINTS, ["a person waves"])
    with pytest.raises(DataFormatError, match="lacks 4 joint"):
        build_corpus(CorpusConfig(str(real_release)))
    corpus = build_corpus(CorpusConfig(str(real_release), on_error="skip"))
    assert corpus.motion_ids == ["00001", "00003"]
    assert [s.id for s in corpus.skipped] == ["00005"]
    assert "LFx_joint" in corpus.skipped[0].reason


def test_a_release_without_usable_motions_is_a_clear_error(tmp_path: Path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataFormatError, match="no usable motion"):
        build_corpus(CorpusConfig(str(tmp_path / "empty")))
