"""Distributed validation: corpus BLEU under two gloo processes equals the single-process figure."""

import os
from pathlib import Path

import lightning as L
import pytest
import torch

from m2l_l2m.data.datamodule import MotionLanguageDataModule
from m2l_l2m.data.datasets import LengthBucketBatchSampler
from m2l_l2m.data.sharding import EvalShardSampler
from m2l_l2m.lit.m2l_module import M2LModule

# The ranks are forked, not spawned as `trainer=ddp_sim` does (tests/cli/test_sweeps.py runs that):
# the reduction across ranks is the subject here, and a spawned pair re-imports torch and Lightning
# (about 8 s a test, against under 1 s). Lightning gives each forked rank one thread on 2 cores.
STRATEGY = "ddp_fork"
NET = {"encoder_units": 16, "decoder_units": 32, "embedding_size": 16, "dropout": 0.0}


class TrainSplitValidation(MotionLanguageDataModule):
    """Validates on the training split: the tiny corpus's 6 validation motions give a BLEU of 0, and
    the equality must be shown on a figure that is not 0 == 0."""

    def val_dataloader(self):  # noqa: ANN201
        return [self.eval_dataloader("train", view) for view in self.val_views]


def _datamodule(release: Path, cache: Path, bucket: bool) -> MotionLanguageDataModule:
    # eval batches of 5 over 47 motions: the two ranks get shards of different sizes, the last batch short
    return TrainSplitValidation(source="kitml", path=str(release), cache_dir=str(cache), batch_size=8,
                                eval_batch_size=5, train_offsets=[0], bucket_by_length=bucket)  # fmt: skip


def _validate(checkpoint: Path, dm: MotionLanguageDataModule, **trainer_kwargs) -> dict[str, float]:
    trainer = L.Trainer(accelerator="cpu", logger=False, enable_progress_bar=False, enable_model_summary=False,
                        use_distributed_sampler=False, **trainer_kwargs)  # fmt: skip
    trainer.validate(M2LModule.load_from_checkpoint(checkpoint), datamodule=dm)
    return {k: float(v) for k, v in trainer.callback_metrics.items()}


@pytest.fixture(scope="module")
def trained(tiny_release: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("ddp")
    # trained on length buckets: the GRUs run every step of a batch's longest motion, 771 steps an
    # epoch in all against 1,214 in random batches (fit 7.0 s -> 4.9 s; BLEU rank 1 0.88)
    dm = _datamodule(tiny_release, root / "cache", bucket=True)
    dm.setup()
    torch.manual_seed(0)
    module = M2LModule(dm.checkpoint_state(), net=NET, optim={"lr": 1e-2}, decoding={"width": 3, "max_length": 10})
    trainer = L.Trainer(max_epochs=10, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, num_sanity_val_steps=0, check_val_every_n_epoch=100)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    trainer.save_checkpoint(root / "m2l.ckpt")
    return root / "m2l.ckpt", root / "cache"


@pytest.fixture
def one_thread():
    """Lightning gives each of the 2 spawned CPU ranks cores / 2 threads (unless OMP_NUM_THREADS
    says otherwise); the single process must compute with as many, or summation orders differ in
    the last bits and a near-tie in the beam can go the other way."""
    from lightning.fabric.utilities.distributed import _suggested_max_num_threads

    before = torch.get_num_threads()
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", _suggested_max_num_threads(2))))
    yield
    torch.set_num_threads(before)


@pytest.mark.slow
@pytest.mark.parametrize("bucket", [False, True], ids=["plain", "length-buckets"])
def test_ddp_sim_validation_bleu_equals_single_process_bleu(trained, tiny_release: Path, bucket: bool, one_thread):
    checkpoint, cache = trained
    single = _validate(checkpoint, _datamodule(tiny_release, cache, bucket), devices=1)
    ddp = _validate(checkpoint, _datamodule(tiny_release, cache, bucket), devices=2, strategy=STRATEGY)
    ranks = [f"val/bleu_rank{k}" for k in (1, 2, 3)]
    assert single[ranks[0]] > 0.05  # a model that says something: the equality is not 0 == 0
    # The ranks' batches differ from the single process's (shards, length buckets per shard), so the
    # last bits of the scores differ (a product's rounding depends on how many rows it has, and the
    # lean beam search changes that as hypotheses finish) and a near-tie between hypotheses can flip:
    # a fresh-clone CI run measured rank 2 at 0.7093 against 0.7105, a full local run rank 1 at
    # 0.9163 against 0.9171. A motion counted twice or left out is what this test guards against:
    # the validation loss, a mean over every target word, catches it at 1e-5.
    for key in ranks:
        assert ddp[key] == pytest.approx(single[key], abs=5e-3), key
    assert ddp["val/loss"] == pytest.approx(single["val/loss"], rel=1e-5)


def test_eval_shards_cover_every_index_once():
    shards = [list(EvalShardSampler(7, rank, 3)) for rank in range(3)]
    assert shards == [[0, 3, 6], [1, 4], [2, 5]]


def test_eval_length_buckets_never_repeat_across_ranks(monkeypatch: pytest.MonkeyPatch):
    import m2l_l2m.data.datasets as datasets

    lengths = list(range(11))
    seen = []
    for rank in (0, 1):
        monkeypatch.setattr(datasets, "world", lambda rank=rank: (rank, 2))
        sampler = LengthBucketBatchSampler(lengths, batch_size=4, shuffle=False, even_ranks=False)
        batches = list(sampler)
        assert len(batches) == len(sampler)
        seen += [i for b in batches for i in b]
    assert sorted(seen) == lengths
    train = LengthBucketBatchSampler(lengths, batch_size=4, shuffle=True)  # training: ranks kept in step
    assert len(train) == 2 and sum(len(b) for b in train) >= 6


@pytest.mark.parametrize("bucket", [False, True])
def test_rank_loaders_share_the_split_and_analysis_loaders_take_it_all(tiny_release, tmp_path, monkeypatch, bucket):
    import m2l_l2m.data.datamodule as datamodule

    dm = _datamodule(tiny_release, tmp_path / "cache", bucket)
    dm.setup()
    everything = [m for b in dm.eval_dataloader("val", "motions") for m in b.motion_ids]
    shards = []
    for rank in (0, 1):
        monkeypatch.setattr(datamodule, "world", lambda rank=rank: (rank, 2))
        shards.append([m for b in dm.eval_dataloader("val", "motions") for m in b.motion_ids])
        assert [m for b in dm.eval_dataloader("val", "motions", shard=False) for m in b.motion_ids] == everything
    assert sorted(shards[0] + shards[1]) == sorted(everything) and not set(shards[0]) & set(shards[1])
    assert len(shards[0]) == (len(everything) + 1) // 2
