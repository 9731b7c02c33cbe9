"""Guo et al.'s published evaluator: a checkpoint of their layout with random weights, written by
the test, loads without unpickling anything, reads sentences as their word vectorizer does, and
serves as the protocol's judge; files that would need unpickling are refused."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
import torch

from m2l_l2m.metrics.published_judge import VIP_WORDS, WordVectors, load_published_judge
from m2l_l2m.models.published_evaluator import PublishedEvaluator, PublishedEvaluatorConfig

WORDS = ["unk", "sos", "eos", "a", "man", "walk", "left", "slowly"]


def _glove(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    np.save(folder / "our_vab_data.npy", np.random.default_rng(0).normal(size=(len(WORDS), 300)).astype(np.float32))
    (folder / "our_vab_words.txt").write_text("\n".join(WORDS) + "\n")
    return folder


def _checkpoint(folder: Path, width: int = 251, **extra: object) -> tuple[Path, PublishedEvaluator]:
    torch.manual_seed(0)
    model = PublishedEvaluator(PublishedEvaluatorConfig(motion_features=width)).eval()
    path = folder / "text_mot_match" / "model" / "finest.tar"
    path.parent.mkdir(parents=True)
    state = {name: getattr(model, name).state_dict() for name in ("text_encoder", "movement_encoder", "motion_encoder")}
    torch.save({**state, "epoch": 7, "iter": 1000, **extra}, path)
    meta = folder / "text_mot_match" / "meta"
    meta.mkdir()
    np.save(meta / "mean.npy", np.zeros(width, np.float32))
    np.save(meta / "std.npy", np.ones(width, np.float32))
    return path, model


def test_sentences_are_read_as_their_word_vectorizer_reads_them(tmp_path: Path):
    words = WordVectors(_glove(tmp_path / "glove"))
    vec, pos = words.token("walk/VERB")
    np.testing.assert_array_equal(vec, words.vectors[WORDS.index("walk")])
    assert "walk" in VIP_WORDS["Act_VIP"] and pos.argmax() == 12  # a VIP word takes its category
    assert words.token("man/NOUN")[1].argmax() == 1 and words.token("a/DET")[1].argmax() == 2
    vec, pos = words.token("zebra/NOUN")  # unknown: the unk vector, POS OTHER
    np.testing.assert_array_equal(vec, words.vectors[0])
    assert pos.argmax() == 14 and words.token("man/XYZ")[1].argmax() == 14
    vectors, pos, length = words.sentence(["a/DET", "man/NOUN", "walk/VERB"])
    assert vectors.shape == (22, 300) and pos.shape == (22, 15) and length == 5
    np.testing.assert_array_equal(vectors[0], words.vectors[1])  # sos ... eos, then unk
    np.testing.assert_array_equal(vectors[4], words.vectors[2])
    np.testing.assert_array_equal(vectors[5:], np.tile(words.vectors[0], (17, 1)))
    assert words.sentence(["a/DET"] * 30)[2] == 22  # at most 20 words


def test_pickled_word_lists_are_refused_with_the_conversion(tmp_path: Path):
    folder = tmp_path / "glove"
    folder.mkdir()
    np.save(folder / "our_vab_data.npy", np.zeros((2, 300), np.float32))
    (folder / "our_vab_words.pkl").write_bytes(b"\x80\x04N.")
    (folder / "our_vab_idx.pkl").write_bytes(b"\x80\x04N.")
    with pytest.raises(ValueError, match=r"only our_vab_words.pkl, our_vab_idx.pkl, which would need unpickling.*"
                       r"convert them once.*our_vab_words.txt"):  # fmt: skip
        WordVectors(folder)
    (folder / "our_vab_words.txt").write_text("unk\n")
    with pytest.raises(ValueError, match="lists 1 words but our_vab_data.npy holds 2 vectors"):
        WordVectors(folder)


def test_their_checkpoint_loads_and_embeds_like_the_model(tmp_path: Path):
    path, model = _checkpoint(tmp_path / "kit")
    judge = load_published_judge(tmp_path / "kit", _glove(tmp_path / "glove"), None, torch.device("cpu"))
    assert judge.layout.width == 251 and judge.layout.names[-1] == "contact_right_1"
    judge.tokens["a man walks left slowly"] = ["a/DET", "man/NOUN", "walk/VERB", "left/ADV", "slowly/ADV"]
    got = judge.embed_sentences(["a man walks left slowly", "a man"])
    words = WordVectors(tmp_path / "glove")
    first = words.sentence(judge.tokens["a man walks left slowly"])
    second = words.sentence(["a/OTHER", "man/OTHER"])
    with torch.no_grad():
        expected = model.embed_texts(torch.tensor(np.stack([first[0], second[0]])),
                                     torch.tensor(np.stack([first[1], second[1]])), torch.tensor([7, 4]))  # fmt: skip
    torch.testing.assert_close(got.detach(), expected)
    motion = torch.randn(2, 40, 252)
    changed = motion.clone()
    changed[1, 20:] = 5.0  # after the motion's 22 frames, cut to 20 (5 steps of 4): never read
    with torch.no_grad():
        a = judge.embed_motions(motion, torch.tensor([40, 22]))
        b = judge.embed_motions(changed, torch.tensor([40, 22]))
        direct = model.embed_motions(motion[:1, :, :251], torch.tensor([40]))
    assert a.shape == (2, 512) and not torch.allclose(a[0], a[1])
    torch.testing.assert_close(a, b)
    torch.testing.assert_close(a[:1], direct)


def test_checkpoints_that_need_unpickling_or_do_not_fit_are_refused(tmp_path: Path):
    device = torch.device("cpu")
    glove = _glove(tmp_path / "glove")
    _checkpoint(tmp_path / "pickled", opt=argparse.Namespace(lr=1e-4))
    with pytest.raises(ValueError, match="finest.tar: not a weights-only checkpoint, refused"):
        load_published_judge(tmp_path / "pickled", glove, None, device)
    path, _ = _checkpoint(tmp_path / "partial")
    state = torch.load(path, weights_only=True)
    del state["motion_encoder"]
    torch.save(state, path)
    with pytest.raises(ValueError, match="no motion_encoder in it"):
        load_published_judge(path, glove, None, device)
    path, _ = _checkpoint(tmp_path / "bad")
    state = torch.load(path, weights_only=True)
    state["text_encoder"]["pos_emb.weight"] = torch.zeros(300, 14)
    torch.save(state, path)
    with pytest.raises(ValueError, match="text_encoder does not fit the architecture"):
        load_published_judge(path, glove, None, device)
    with pytest.raises(ValueError, match="needs its word vectors: protocol.word_vectors="):
        load_published_judge(_checkpoint(tmp_path / "fine")[0], None, None, device)
    with pytest.raises(ValueError, match="no finest.tar"):
        load_published_judge(tmp_path / "glove", glove, None, device)


def test_the_protocol_collects_with_the_published_judge(tmp_path: Path):
    from types import SimpleNamespace

    from m2l_l2m.data.humanml3d_features import feature_names
    from m2l_l2m.data.motion import NormStats
    from m2l_l2m.data.root import MotionLayout
    from m2l_l2m.evaluation.protocol import ProtocolCollector

    _checkpoint(tmp_path / "kit")
    judge = load_published_judge(tmp_path / "kit", _glove(tmp_path / "glove"), None, torch.device("cpu"))
    layout = MotionLayout(feature_names(251))
    norm = NormStats(np.full(251, 0.5, np.float32), np.full(251, 2.0, np.float32))
    collector = ProtocolCollector(judge, layout, norm, torch.device("cpu"))
    texts = [f"a man walk {'left ' * (i % 3)}slowly".strip() for i in range(40)]
    motion = torch.cat([torch.randn(40, 30, 251), torch.ones(40, 30, 1)], -1)
    collector.add_recorded(SimpleNamespace(texts=texts, motion=motion, motion_lengths=torch.full((40,), 30)))
    text, real = collector.recorded()
    assert text.shape == real.shape == (40, 512)
    # the generator's z-scores are turned into the judge's: x_judge = (x * 2 + 0.5 - 0) / 1
    with torch.no_grad():
        direct = judge.model.embed_motions(motion[:1, :, :251] * 2.0 + 0.5, torch.tensor([30]))
    np.testing.assert_allclose(real[0], direct[0].numpy(), atol=1e-4)


def _feature_folder(folder: Path, count: int, width: int = 251, repeat: int = 1, split: bool = False) -> Path:
    """``count`` sentences (``repeat`` motions each) in the HumanML3D layout; with ``split``, the
    first half listed in ``train.txt`` and the rest in ``test.txt``."""
    rng = np.random.default_rng(count * repeat + width)
    (folder / "new_joint_vecs").mkdir(parents=True)
    (folder / "texts").mkdir()
    ids = []
    for i in range(count):
        for k in range(repeat):
            motion_id = f"{i:05d}_{k}"
            motion = rng.normal(size=(24 + i % 8, width)).astype(np.float32)
            np.save(folder / "new_joint_vecs" / f"{motion_id}.npy", motion)
            (folder / "texts" / f"{motion_id}.txt").write_text(f"a man walk {'left ' * (i % 4)}number {i}#a/DET#0#0\n")
            ids.append(motion_id)
    if split:
        half = len(ids) // 2
        for name, listed in (("train", ids[:half]), ("val", []), ("test", ids[half:])):
            (folder / f"{name}.txt").write_text("".join(f"{i}\n" for i in listed))
    return folder


def test_m2l_protocol_scores_a_folder_of_generated_motions(tmp_path: Path, capsys):
    import json

    from m2l_l2m.cli.main import main

    _checkpoint(tmp_path / "kit")
    real = _feature_folder(tmp_path / "real", 80, split=True)
    generated = _feature_folder(tmp_path / "gen", 4, repeat=10)  # 4 sentences, 10 generations each ...
    for i in range(32):  # ... and 32 more of one generation each
        np.save(generated / "new_joint_vecs" / f"x{i}.npy", np.zeros((24, 251), np.float32))
        (generated / "texts" / f"x{i}.txt").write_text(f"sentence {i}#s/X#0#0\n")
    common = ["--real", str(real), "--evaluator", str(tmp_path / "kit"), "--word-vectors", str(_glove(tmp_path / "g")),
              "--repeats", "3"]  # fmt: skip
    assert main(["protocol", str(generated), *common, "--out", str(tmp_path / "out")]) == 0
    protocol = json.loads((tmp_path / "out" / "protocol.json").read_text())
    assert protocol["sentences"] == 72 and protocol["published"] is True and protocol["split"] == "test"
    row = protocol["models"]["gen"]
    assert set(row) == {"top1", "top2", "top3", "fid", "mm_dist", "diversity", "multimodality"}
    assert 0 <= row["top1"]["mean"] <= row["top2"]["mean"] <= row["top3"]["mean"] <= 1
    assert row["multimodality"]["mean"] > 0 and "multimodality" not in protocol["real"]
    assert "| Real |" in (tmp_path / "out" / "protocol.md").read_text() and "| gen |" in capsys.readouterr().out
    few = _feature_folder(tmp_path / "few", 20)
    assert main(["protocol", str(few), *common, "--out", str(tmp_path / "out2")]) == 2
    assert "needs at least 32 sentences: 20 generated, 40 recorded in test" in capsys.readouterr().err
    wide = _feature_folder(tmp_path / "wide", 33, width=263)
    assert main(["protocol", str(wide), *common, "--out", str(tmp_path / "out3")]) == 2
    assert "the generated motions have 263 features, the evaluator reads 251" in capsys.readouterr().err


def test_protocol_folders_cut_caption_spans_at_the_layouts_frame_rate(tmp_path: Path):
    from m2l_l2m.evaluation.protocol import _folder_pairs, _in_split

    folder = _feature_folder(tmp_path / "f", 4, split=True)
    (folder / "texts" / "00003_0.txt").write_text("a man waves#a/DET#1#2\n")  # 24 + 3 frames at 12.5 Hz
    pairs = _folder_pairs(str(folder))
    texts, motions, parents = pairs
    assert texts[-1] == "a man waves" and parents[-1] == "00003_0"
    assert motions[-1].shape == (25 - 12, 251)  # frames 12.5 * 1 .. 12.5 * 2, as Guo's loader cuts them
    train, _ = _in_split(pairs, str(folder), "train")
    assert train == texts[:2]  # the first half of the motions is listed in train.txt


@pytest.mark.slow  # 9.4 s: the default suite stays under 5 min (the guard's rules: tests/data/test_humanml3d_units.py)
def test_m2l_protocol_warns_when_the_generated_motions_are_in_other_units(tiny_release, tmp_path: Path, capsys):
    """A scaled copy of an export (every position 1.7x: a 1.75 m body against the 1 m reference
    body) against the evaluator's Mean of the export itself: one warning line per guarded block,
    and the tables are still written."""
    import json
    import re
    import shutil

    from m2l_l2m.cli.main import main
    from m2l_l2m.data.humanml3d_export import export_humanml3d
    from m2l_l2m.data.humanml3d_units import block_slices

    real = export_humanml3d(tiny_release, tmp_path / "real").out
    _checkpoint(tmp_path / "kit")
    meta = tmp_path / "kit" / "text_mot_match" / "meta"
    shutil.copy(real / "Mean.npy", meta / "mean.npy")
    shutil.copy(real / "Std.npy", meta / "std.npy")
    scaled = tmp_path / "scaled"
    shutil.copytree(real, scaled)
    cuts = block_slices(251)
    for path in (scaled / "new_joint_vecs").glob("*.npy"):
        features = np.load(path)
        for block in ("root height", "ric", "root linear velocity", "local velocities"):
            features[:, cuts[block]] *= 1.7
        np.save(path, features)
    common = ["--real", str(real), "--evaluator", str(tmp_path / "kit"), "--word-vectors", str(_glove(tmp_path / "g")),
              "--split", "train", "--repeats", "2"]  # fmt: skip
    assert main(["protocol", str(real), *common, "--out", str(tmp_path / "same")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["protocol", str(scaled), *common, "--out", str(tmp_path / "out")]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("m2l: warning: the generated motions' ") for line in lines)
    # the Mean is the training split's, the folder every motion's: about 1.7
    assert re.search(r"root height is 1\.[67]\dx the evaluator's Mean", lines[0])
    assert re.search(r"ric is 1\.[67]\dx", lines[1])
    protocol = json.loads((tmp_path / "out" / "protocol.json").read_text())
    assert len(protocol["units_warnings"]) == 2 and "top3" in protocol["models"]["scaled"]
    assert "**Units warning:** the generated motions' root height" in (tmp_path / "out" / "protocol.md").read_text()


def test_the_collector_checks_the_generated_motions_units_against_the_judges_mean(tmp_path: Path):
    """m2l-eval's path: the rank-1 generated motions, un-z-scored into the judge's raw features,
    against the judge's Mean (here the published KIT-ML statistics)."""
    from types import SimpleNamespace

    from helpers import FIXTURES

    from m2l_l2m.data.humanml3d_features import feature_names
    from m2l_l2m.data.humanml3d_units import block_slices
    from m2l_l2m.data.motion import NormStats
    from m2l_l2m.data.root import MotionLayout
    from m2l_l2m.evaluation.protocol import ProtocolCollector

    _checkpoint(tmp_path / "kit")
    meta = tmp_path / "kit" / "text_mot_match" / "meta"
    mean = np.load(FIXTURES / "kitml-statistics" / "kit_mean.npy").astype(np.float32)
    std = np.load(FIXTURES / "kitml-statistics" / "kit_std.npy").astype(np.float32)
    np.save(meta / "mean.npy", mean)
    np.save(meta / "std.npy", std)
    judge = load_published_judge(tmp_path / "kit", _glove(tmp_path / "glove"), None, torch.device("cpu"))

    def collect(scale: float) -> list[str]:
        layout, norm = MotionLayout(feature_names(251)), NormStats(mean, std)
        collector = ProtocolCollector(judge, layout, norm, torch.device("cpu"))
        raw = np.tile(mean, (2, 3, 20, 1)).astype(np.float64)
        for block in ("root height", "ric"):
            raw[..., block_slices(251)[block]] *= scale
        z = torch.from_numpy(((raw - mean) / std).astype(np.float32))
        frames = torch.cat([z, torch.ones(2, 3, 20, 1)], -1)
        batch = SimpleNamespace(texts=["a man walk", "a man walk left"], motion=frames[:, 0],
                                motion_lengths=torch.tensor([20, 12]))  # fmt: skip
        collector.add(batch, SimpleNamespace(frames=frames, lengths=torch.tensor([[20] * 3, [12] * 3])))
        return collector.units_warnings()

    assert collect(1.0) == []
    lines = collect(1.75)
    assert len(lines) == 2 and "root height is 1.75x" in lines[0] and "ric is 1.75x" in lines[1]
