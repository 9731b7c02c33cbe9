from pathlib import Path

import pytest
import torch

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.datasets import LengthBucketBatchSampler
from m2l_l2m.data.text import EOS_ID, PAD_ID, SOS_ID


@pytest.fixture
def dm(tiny_release: Path, tmp_path: Path) -> MotionLanguageDataModule:
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=str(tmp_path / "cache"),
                                      batch_size=8)  # fmt: skip
    module.prepare_data()
    module.setup("fit")
    return module


def test_training_set_pairs_each_annotation_with_all_ten_offsets(dm: MotionLanguageDataModule):
    c = dm.corpus
    n_annotations = sum(len(c.annotations[i]) for i in c.splits["train"])
    assert len(dm.dataset("train", "train")) == 10 * n_annotations
    assert len(dm.dataset("val", "annotations")) == sum(len(c.annotations[i]) for i in c.splits["val"])
    motions = dm.dataset("test", "motions")
    assert len(motions) == len(c.splits["test"])
    assert len({motions[i].motion_id for i in range(len(motions))}) == len(motions)


def test_batch_shapes_masks_and_word_framing(dm: MotionLanguageDataModule):
    batch = next(iter(dm.train_dataloader()))
    b = len(batch)
    assert b == 8
    assert batch.motion.ndim == 3 and batch.motion.shape[0] == b and batch.motion.shape[2] == 45
    assert batch.motion.shape[1] == int(batch.motion_lengths.max())
    for i in range(b):
        n = int(batch.motion_lengths[i])
        assert batch.motion[i, :n, 44].eq(1).all() and batch.motion[i, n:].eq(0).all()
        length = int(batch.word_lengths[i])
        assert batch.words[i, 0] == SOS_ID and batch.words[i, length - 1] == EOS_ID
        assert batch.words[i, length:].eq(PAD_ID).all()
        assert dm.vocab.decode(batch.words[i].tolist()) == batch.texts[i].split()
        assert batch.texts[i] in batch.references[i]
    assert batch.words.dtype == torch.long and batch.motion.dtype == torch.float32


def test_eval_motion_view_carries_all_references(dm: MotionLanguageDataModule):
    batch = next(iter(dm.eval_dataloader("val", "motions")))
    c = dm.corpus
    for motion_id, refs in zip(batch.motion_ids, batch.references):
        assert refs == c.annotations[c.motion_ids.index(motion_id)]


def test_pad_to_dataset_uses_the_longest_motion(tiny_release: Path, tmp_path: Path):
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, pad_to="dataset",
                                      batch_size=4)  # fmt: skip
    module.setup()
    batch = next(iter(module.val_dataloader()[0]))
    assert batch.motion.shape[1] == module.max_motion_steps() <= 300


def test_length_buckets_cover_every_index_once_with_similar_lengths():
    lengths = [(i * 37) % 100 for i in range(300)]
    sampler = LengthBucketBatchSampler(lengths, batch_size=10, shuffle=True, seed=0, pool_batches=30)
    batches = list(sampler)
    assert sorted(i for b in batches for i in b) == list(range(300))
    spread = max(max(lengths[i] for i in b) - min(lengths[i] for i in b) for b in batches)
    assert spread <= 10
    sampler.set_epoch(1)
    assert list(sampler) != batches and len(sampler) == 30


def test_bucketed_dataloader(tiny_release: Path, tmp_path: Path):
    module = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None,
                                      bucket_by_length=True, batch_size=16)  # fmt: skip
    module.setup()
    total = sum(len(b) for b in module.train_dataloader())
    assert total == len(module.dataset("train", "train"))


def test_missing_kitml_path_is_a_clear_error(tmp_path: Path):
    with pytest.raises(ValueError, match="data=kitml needs data.path"):
        MotionLanguageDataModule(source="kitml")
    with pytest.raises(FileNotFoundError, match="data.path does not exist: .*nowhere.zip"):
        MotionLanguageDataModule(source="kitml", path=str(tmp_path / "nowhere.zip"))
    with pytest.raises(ValueError, match="offsets must lie"):
        MotionLanguageDataModule(source="kitml", path=str(tmp_path), eval_offset=10)


def test_synthetic_source_generates_on_first_use_and_reuses(tmp_path: Path):
    module = MotionLanguageDataModule(source="synthetic", preset="tiny", seed=3, data_root=str(tmp_path / "data"),
                                      cache_dir=str(tmp_path / "cache"))  # fmt: skip
    first = module.release_path()
    assert first.is_dir() and len(list(first.iterdir())) == 180
    stamp = (first / sorted(p.name for p in first.iterdir())[0]).stat().st_mtime_ns
    assert module.release_path() == first
    assert (first / sorted(p.name for p in first.iterdir())[0]).stat().st_mtime_ns == stamp


def test_checkpoint_state_makes_the_data_unnecessary(dm: MotionLanguageDataModule):
    state = dm.checkpoint_state()
    assert state["vocab"] == dm.vocab.words
    assert len(state["norm"]["mean"]) == 44
    assert state["data_config"]["batch_size"] == 8
