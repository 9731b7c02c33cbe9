"""The HumanML3D layout: Guo et al.'s feature vector, the reader (on small folders written here and
on hostile files) and the exporter (the tiny synthetic corpus written, then read back)."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.cli.main import main
from m2l_l2m.data.corpus import CorpusConfig, build_corpus
from m2l_l2m.data.errors import DataFormatError
from m2l_l2m.data.humanml3d import iter_humanml3d, parse_caption, read_statistics
from m2l_l2m.data.humanml3d_features import (
    KIT_SKELETON,
    canonical_positions,
    feature_names,
    group_std,
    motion_features,
    recover_from_ric,
)
from m2l_l2m.data.kitml import SkippedRecord

WIDTH = 11  # any width is read; names and frame rate then come from the config


def _write(folder: Path, motions: dict[str, tuple[np.ndarray, list[str]]], splits: dict[str, list[str]] | None = None,
           stats: tuple[np.ndarray, np.ndarray] | None = None) -> Path:  # fmt: skip
    (folder / "new_joint_vecs").mkdir(parents=True, exist_ok=True)
    (folder / "texts").mkdir(exist_ok=True)
    for motion_id, (features, lines) in motions.items():
        np.save(folder / "new_joint_vecs" / f"{motion_id}.npy", features)
        (folder / "texts" / f"{motion_id}.txt").write_text("".join(line + "\n" for line in lines))
    for name, ids in (splits or {}).items():
        (folder / f"{name}.txt").write_text("".join(i + "\n" for i in ids))
    if stats is not None:
        np.save(folder / "Mean.npy", stats[0])
        np.save(folder / "Std.npy", stats[1])
    return folder


def _ramp(frames: int, start: float = 0.0) -> np.ndarray:
    return (start + np.arange(frames * WIDTH, dtype=np.float32).reshape(frames, WIDTH) / 100).astype(np.float32)


@pytest.fixture
def small_folder(tmp_path: Path) -> Path:
    motions = {
        "000001": (_ramp(40), ["a man walks forward.#a/DET man/NOUN walk/VERB forward/ADV#0.0#0.0",
                               "he waves#he/PRON wave/VERB#1.0#2.0"]),
        "000002": (_ramp(30, 1.0), ["a person jumps#a/DET person/NOUN jump/VERB#0#0"]),
        "000003": (_ramp(25, 2.0), ["someone sits down#someone/PRON sit/VERB down/ADP#0.0#0.0"]),
        "000004": (_ramp(20, 3.0), ["someone kneels#someone/PRON kneel/VERB#0.0#0.0"]),
    }  # fmt: skip
    splits = {"train": ["000001", "000002"], "val": ["000003"], "test": ["000004"]}
    stats = (np.full(WIDTH, 0.5, np.float32), np.full(WIDTH, 2.0, np.float32))
    return _write(tmp_path / "h3d", motions, splits, stats)


def test_caption_lines_parse_with_their_time_span():
    c = parse_caption("a man walks.#a/DET man/NOUN walk/VERB#1.5#4", "t.txt", 3)
    assert (c.text, c.tokens, c.start, c.end, c.whole) == ("a man walks.", ("a/DET", "man/NOUN", "walk/VERB"),
                                                           1.5, 4.0, False)  # fmt: skip
    assert parse_caption("x#x/X#0.0#0.0", "t.txt", 1).whole
    assert parse_caption("x#x/X#nan#0.0".replace("nan", ""), "t.txt", 1).whole  # an empty field is 0
    with pytest.raises(DataFormatError, match=r"t.txt: line 3: expected text#tokens#start#end \(4 fields\), got 2"):
        parse_caption("a man walks#a/DET", "t.txt", 3)
    with pytest.raises(DataFormatError, match="line 2: start and end must be seconds"):
        parse_caption("a#a/X#one#2", "t.txt", 2)
    with pytest.raises(DataFormatError, match="bad time span 3#1"):
        parse_caption("a#a/X#3#1", "t.txt", 1)


def test_a_folder_reads_into_the_corpus_with_its_spans_splits_and_statistics(small_folder: Path):
    config = CorpusConfig(path=str(small_folder), layout="humanml3d", frame_rate=10.0)
    corpus = build_corpus(config)
    assert corpus.motion_ids == ["000001", "000001@1-2", "000002", "000003", "000004"]
    # the span 1 s to 2 s at 10 Hz is frames 10..19, in its parent's split
    span = corpus.norm.denormalize(corpus.joints[1].numpy())
    np.testing.assert_allclose(span, _ramp(40)[10:20], atol=1e-5)
    assert {name: [corpus.motion_ids[i] for i in ids] for name, ids in corpus.splits.items()} == {
        "train": ["000001", "000001@1-2", "000002"], "val": ["000003"], "test": ["000004"]}  # fmt: skip
    assert corpus.annotations[0] == ["a man walks forward"] and corpus.annotations[1] == ["he waves"]
    # z-scores use the folder's Mean.npy and Std.npy
    np.testing.assert_allclose(corpus.joints[2].numpy(), (_ramp(30, 1.0) - 0.5) / 2.0, atol=1e-5)
    assert corpus.stats["before"]["motions"] == 5 and corpus.stats["before"]["annotations"] == 5


def test_without_split_files_or_statistics_the_corpus_makes_its_own(tmp_path: Path):
    motions = {f"{i:06d}": (_ramp(20, float(i)), [f"motion {i}#m/X#0#0"]) for i in range(10)}
    corpus = build_corpus(CorpusConfig(path=str(_write(tmp_path / "h", motions)), layout="humanml3d", frame_rate=10.0))
    assert sum(len(v) for v in corpus.splits.values()) == 10 and corpus.splits["test"]
    train = np.concatenate([_ramp(20, float(corpus.motion_ids[i])) for i in corpus.splits["train"]])
    np.testing.assert_allclose(corpus.norm.mean, train.mean(0), rtol=1e-5)


def test_an_unknown_width_needs_a_frame_rate(small_folder: Path):
    with pytest.raises(ValueError, match="width 11 are neither KIT-ML's .* set data.frame_rate"):
        build_corpus(CorpusConfig(path=str(small_folder), layout="humanml3d"))


def _hostile(folder: Path, name: str) -> None:
    vecs = folder / "new_joint_vecs"
    if name == "pickle":
        np.save(vecs / "000002.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    elif name == "raw-pickle":
        (vecs / "000002.npy").write_bytes(pickle.dumps({"a": 1}))
    elif name == "width":
        np.save(vecs / "000002.npy", np.zeros((10, WIDTH + 1), np.float32))
    elif name == "nan":
        bad = _ramp(10)
        bad[7, 3] = np.nan
        np.save(vecs / "000002.npy", bad)
    elif name == "rank":
        np.save(vecs / "000002.npy", np.zeros((10, WIDTH, 2), np.float32))
    elif name == "caption":
        (folder / "texts" / "000002.txt").write_text("no fields here\n")
    elif name == "no-caption":
        (folder / "texts" / "000002.txt").unlink()


@pytest.mark.parametrize(
    ("hostile", "message"),
    [
        ("pickle", "000002.npy: not a plain numeric .npy array"),
        ("raw-pickle", "000002.npy: not a plain numeric .npy array"),
        ("width", "000002.npy: expected 11 columns like the other motions, got 12"),
        ("nan", "000002.npy: frame 7: value is not finite"),
        ("rank", "000002.npy: expected 2 dimensions"),
        ("caption", r"000002.txt: line 1: expected text#tokens#start#end \(4 fields\), got 1"),
        ("no-caption", "000002.txt: record 000002: missing caption file"),
    ],
)
def test_hostile_files_are_named_and_can_be_skipped(small_folder: Path, hostile: str, message: str):
    _hostile(small_folder, hostile)
    with pytest.raises(DataFormatError, match=message):
        list(iter_humanml3d(small_folder, frame_rate=10.0))
    skipped: list[SkippedRecord] = []
    ids = [r.id for r in iter_humanml3d(small_folder, on_error="skip", skipped=skipped, frame_rate=10.0)]
    assert ids == ["000001", "000001@1-2", "000003", "000004"]
    assert [s.id for s in skipped] == ["000002"] and message.split(": ")[-1].replace("\\", "") in skipped[0].reason


def test_statistics_come_in_pairs_and_must_be_positive(small_folder: Path):
    (small_folder / "Std.npy").unlink()
    with pytest.raises(DataFormatError, match="Std.npy: Mean.npy and Std.npy come together"):
        read_statistics(small_folder, WIDTH)
    np.save(small_folder / "Std.npy", np.r_[np.ones(WIDTH - 1), 0.0].astype(np.float32))
    with pytest.raises(DataFormatError, match="Std.npy: column 10: standard deviation <= 0"):
        read_statistics(small_folder, WIDTH)


def test_feature_names_follow_guos_blocks():
    names = feature_names(251)
    assert len(names) == 251 and names[:5] == ("root_rot_vel", "root_vel_x", "root_vel_z", "root_y", "ric_1_x")
    assert names[64] == "rot_1_0" and names[184] == "vel_0_x" and names[-4:] == (
        "contact_left_0", "contact_left_1", "contact_right_0", "contact_right_1")  # fmt: skip
    assert len(feature_names(263)) == 263 and feature_names(5) == ("f000", "f001", "f002", "f003", "f004")


def test_group_std_averages_each_block():
    std = np.arange(1, 252, dtype=np.float64)
    out = group_std(std, 21)
    assert out[0] == 1 and np.all(out[1:3] == 2.5) and out[3] == 4
    assert np.all(out[4:64] == std[4:64].mean()) and np.all(out[247:] == std[247:].mean())


def _walk(frames: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A rigid 21-joint body walking along +x (facing +x) and turning 0.1 rad a frame after frame 6."""
    rng = np.random.default_rng(0)
    body = rng.normal(0, 100, (21, 3))
    body[KIT_SKELETON.face[0]], body[KIT_SKELETON.face[1]] = (0, 900, 100), (0, 900, -100)  # hips across z
    body[KIT_SKELETON.face[2]], body[KIT_SKELETON.face[3]] = (0, 1400, 150), (0, 1400, -150)
    body[0] = (0, 950, 0)
    positions, rotations = [], []
    for t in range(frames):
        a = 0.1 * max(0, t - 6)
        turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
        positions.append(body @ turn.T + (50.0 * t, 0, 0))
        rotations.append(np.repeat(turn[None], 21, 0))
    return np.array(positions), np.array(rotations)


def test_features_of_a_scripted_walk_and_their_recovery():
    positions, rotations = _walk()
    canon = canonical_positions(positions, KIT_SKELETON)
    assert canon[..., 1].min() == pytest.approx(0.0) and np.allclose(canon[0, 0, [0, 2]], 0.0)
    features = motion_features(canon, rotations, KIT_SKELETON)
    assert features.shape == (11, 251)
    # after facing +z, 50 mm a frame straight ahead; the heading changes by 0.1 rad (half: 0.05) after frame 6
    np.testing.assert_allclose(features[:6, 1:3], [[0.0, 50.0]] * 6, atol=1e-3)
    np.testing.assert_allclose(np.abs(features[:6, 0]), 0.0, atol=1e-6)
    np.testing.assert_allclose(np.abs(features[6:, 0]), 0.05, atol=1e-5)
    # a rigid body: every joint's rotation relative to its parent is the identity
    identity = np.tile([1, 0, 0, 0, 1, 0], (11, 20, 1))
    np.testing.assert_allclose(features[:, 64:184].reshape(11, 20, 6), identity, atol=1e-6)
    np.testing.assert_allclose(recover_from_ric(features, 21), canon[:-1], atol=1e-3)


def test_an_export_of_the_synthetic_corpus_reads_back(tiny_release: Path, tmp_path: Path, capsys):
    out = tmp_path / "kit-h3d"
    assert main(["data", "export-humanml3d", str(tiny_release), "--out", str(out)]) == 0
    assert "motions (train" in capsys.readouterr().out
    ids = sorted(p.stem for p in (out / "new_joint_vecs").glob("*.npy"))
    assert ids and {p.stem for p in (out / "new_joints").glob("*.npy")} == set(ids)
    assert sorted(sum((Path(out / f"{s}.txt").read_text().split() for s in ("train", "val", "test")), [])) == ids
    features = np.load(out / "new_joint_vecs" / f"{ids[0]}.npy")
    joints = np.load(out / "new_joints" / f"{ids[0]}.npy")
    assert features.shape == (joints.shape[0] - 1, 251) and joints.shape[1:] == (21, 3)
    np.testing.assert_allclose(recover_from_ric(features, 21), joints[:-1], atol=0.05)  # mm
    assert 450 < features[:, 3].mean() < 650  # the pelvis about 0.53 of the 1 m reference body above the floor
    assert (out / "texts" / f"{ids[0]}.txt").read_text().split("\n")[0].endswith("#0#0")
    corpus = build_corpus(CorpusConfig(path=str(out), layout="humanml3d"))
    assert set(corpus.motion_ids) <= set(ids) and corpus.norm.mean.shape == (251,)
    i = corpus.motion_ids.index(ids[0])
    np.testing.assert_allclose(corpus.norm.denormalize(corpus.joints[i].numpy()), features, atol=1e-3)
    assert main(["data", "stats", str(out), "--json"]) == 0
    assert '"layout": "HumanML3D layout, 12.5 Hz"' in capsys.readouterr().out
    assert main(["data", "export-humanml3d", str(tiny_release), "--out", str(out)]) == 2
    assert f"{out} is not empty (force=True, or --force, overwrites it)" in capsys.readouterr().err


@pytest.fixture(scope="module")
def exported(tiny_release: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from m2l_l2m.data.humanml3d_export import export_humanml3d

    return export_humanml3d(tiny_release, tmp_path_factory.mktemp("h3d") / "kit").out


def test_the_data_module_reads_the_layout_with_its_feature_names(exported: Path, tmp_path: Path):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule

    with pytest.raises(ValueError, match="data=humanml3d needs data.path: a folder in the HumanML3D layout"):
        MotionLanguageDataModule(source="humanml3d")
    with pytest.raises(FileNotFoundError, match="is not in the HumanML3D layout"):
        MotionLanguageDataModule(source="humanml3d", path=str(tmp_path))
    dm = MotionLanguageDataModule(source="humanml3d", path=str(exported), cache_dir=str(tmp_path / "cache"),
                                  downsample_factor=1, batch_size=4)  # fmt: skip
    dm.prepare_data()
    dm.setup()
    assert dm.num_joints == 251 and dm.layout.names[:2] == ("root_rot_vel", "root_vel_x")
    assert dm.checkpoint_state()["joints"][-1] == "contact_right_1"
    batch = next(iter(dm.train_dataloader()))
    assert batch.motion.shape[0] == 4 and batch.motion.shape[2] == 252  # 251 features and the active flag
    again = MotionLanguageDataModule(source="humanml3d", path=str(exported), cache_dir=str(tmp_path / "cache"),
                                     downsample_factor=1)  # fmt: skip
    again.setup()  # from the cache
    assert again.corpus.motion_ids == dm.corpus.motion_ids


@pytest.mark.slow
def test_the_paper_model_trains_on_the_layout(exported: Path, tmp_path: Path):
    from helpers import run_tool

    run = tmp_path / "run"
    run_tool("m2l-train", "experiment=smoke", "task=m2l", "data=humanml3d", f"data.path={exported}", "logger=none",
             "trainer.max_epochs=1", "trainer.limit_train_batches=2", "trainer.limit_val_batches=1",
             f"paths.output_root={tmp_path}", f"hydra.run.dir={run}")  # fmt: skip
    assert (run / "checkpoints" / "last.ckpt").is_file()


def test_a_real_humanml3d_motion_reads_back_to_its_published_joints(tmp_path: Path):
    """The published HumanML3D motion 012314 (tests/fixtures/humanml3d-sample, PROVENANCE.md): read
    through the layout's reader and the corpus of ``data=humanml3d``, its 263 features give its
    published joint positions through ``recover_from_ric`` to 1e-5 m. It has no caption file in
    the repository; the test writes one, its words ours."""
    import shutil

    from helpers import FIXTURES

    from m2l_l2m.data.humanml3d_features import recover_from_ric

    sample = FIXTURES / "humanml3d-sample"
    folder = tmp_path / "HumanML3D"
    shutil.copytree(sample, folder)
    (folder / "texts").mkdir()
    (folder / "texts" / "012314.txt").write_text("a person serves a tennis ball#a/DET person/NOUN#0.0#0.0\n")
    (record,) = list(iter_humanml3d(folder))
    joints = np.load(sample / "new_joints" / "012314.npy")
    assert record.features.shape == (170, 263) and joints.shape == (170, 22, 3)
    np.testing.assert_allclose(recover_from_ric(record.features, 22), joints, atol=1e-5, rtol=0)
    corpus = build_corpus(CorpusConfig(path=str(folder), layout="humanml3d"))
    assert corpus.motion_ids == ["012314"] and corpus.norm.mean.shape == (263,)
    np.testing.assert_allclose(corpus.norm.mean, np.load(sample / "Mean.npy"), rtol=1e-6)  # its own statistics
