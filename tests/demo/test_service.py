"""The demo's answers without the page: ranked motions and descriptions, and messages for bad input."""

from __future__ import annotations

import zipfile
from pathlib import Path

from helpers import REAL_MMM

from m2l_l2m.data.mmm import read_mmm
from m2l_l2m.demo import service as service_module


def test_generate_gives_ranked_animated_motions_with_round_trip_descriptions(demo_service, tmp_path: Path):
    answer = demo_service.generate("a person walks forward", width=3, seed=1)
    assert answer.message == "" and answer.unknown_words == []
    assert [m.rank for m in answer.motions] == [1, 2, 3]
    scores = [m.log_likelihood for m in answer.motions]
    assert scores == sorted(scores, reverse=True)
    for m in answer.motions:
        assert m.animation.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
        with zipfile.ZipFile(answer.archive) as z:
            z.extract(m.mmm, tmp_path)
        assert read_mmm(tmp_path / m.mmm).num_frames == round(m.seconds * 10 - 1) * 10 + 1  # 10 Hz steps, 100 Hz
        assert not (m.animation.parent / m.mmm).exists()  # only in the zip
        assert isinstance(m.description, str) and m.caption.startswith(f"{m.rank}. log p = ")
    assert answer.archive is not None and answer.archive.stat().st_size > 0
    again = demo_service.generate("a person walks forward", width=3, seed=1)
    assert [m.log_likelihood for m in again.motions] == scores  # seeded


def test_generate_names_unknown_words_and_refuses_empty_or_unknown_sentences(demo_service):
    answer = demo_service.generate("a person walks zorblat", width=2)
    assert answer.unknown_words == ["zorblat"] and "zorblat" in answer.message and len(answer.motions) == 2
    for sentence in ("", "   ", "!!!"):
        empty = demo_service.generate(sentence)
        assert empty.motions == [] and "Type a sentence" in empty.message
    unknown = demo_service.generate("zorblat quux zorblat")
    assert unknown.motions == [] and "None of the words" in unknown.message and "zorblat" in unknown.message


def test_the_line_under_an_answer_names_the_words_read_by_vector_and_those_not_read():
    assert service_module.reading_message([], []) == ""
    assert service_module.reading_message(["strolls"], ["zorblat"]) == (
        "read by their word vectors only (not in training): strolls; not in the vocabulary (read as unknown): zorblat"
    )
    assert service_module.reading_message([], ["zorblat"]) == "not in the vocabulary (read as unknown): zorblat"
    assert service_module.reading_message([], ["zorblat"], {"strolls": "walks", "hops": "jumps"}) == (
        "read through WordNet: strolls as walks, hops as jumps; not in the vocabulary (read as unknown): zorblat"
    )


def test_describe_a_file_and_a_corpus_motion(demo_service):
    answer = demo_service.describe(REAL_MMM, width=3)
    assert answer.message == "" and answer.motion_id == "00001" and len(answer.descriptions) == 3
    log_probs = [lp for _, lp in answer.descriptions]
    assert log_probs == sorted(log_probs, reverse=True) and all(lp < 0 for lp in log_probs)
    assert answer.animation is not None and answer.animation.is_file() and answer.annotations is None
    choices = demo_service.corpus_choices()
    assert choices and all(label.startswith(motion_id + ": ") for label, motion_id in choices)
    picked = demo_service.describe(corpus_id=choices[0][1], width=2)
    assert picked.motion_id == choices[0][1] and len(picked.descriptions) == 2 and picked.annotations


def test_bad_uploads_get_a_message_and_the_next_call_still_works(demo_service, broken_mmm, tmp_path: Path,
                                                                  monkeypatch):  # fmt: skip
    broken = demo_service.describe(broken_mmm)
    assert broken.descriptions == [] and broken.message.startswith("Cannot read this motion: ")
    assert "broken_mmm.xml" in broken.message
    hostile = tmp_path / "hostile_mmm.xml"
    hostile.write_text('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "aaaa">]><MMM>&a;</MMM>')
    assert demo_service.describe(hostile).message.startswith("Cannot read this motion: ")
    monkeypatch.setattr(service_module, "MAX_UPLOAD_BYTES", 1000)
    huge = demo_service.describe(REAL_MMM)
    assert "larger than" in huge.message and huge.descriptions == []
    monkeypatch.undo()
    assert demo_service.describe(None).message.startswith("Upload an MMM motion file")
    assert len(demo_service.describe(REAL_MMM, width=2).descriptions) == 2


def test_each_generator_is_described_by_the_first_describer_that_reads_it():
    from types import SimpleNamespace

    from m2l_l2m.data.root import ROOT_FEATURES, MotionLayout
    from m2l_l2m.demo.service import _first_reader

    joints = ("a", "b")
    paper, root = MotionLayout(joints), MotionLayout(joints, ROOT_FEATURES)
    root_describer, paper_describer = SimpleNamespace(layout=root), SimpleNamespace(layout=paper)
    describers = [root_describer, paper_describer]
    assert _first_reader(SimpleNamespace(layout=root), describers) is root_describer
    assert _first_reader(SimpleNamespace(layout=paper), describers) is paper_describer  # no root block to read
    assert _first_reader(SimpleNamespace(layout=paper), [root_describer]) is None
    assert _first_reader(SimpleNamespace(layout=MotionLayout(("c",))), describers) is None  # other joints


def test_a_page_with_two_generators_answers_with_the_chosen_one(smoke_run, l2m_run, tokens_run, tmp_path: Path):
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.demo.service import DemoService, generator_label
    from m2l_l2m.lit.loading import load_module

    m2l = load_module(resolve_checkpoint_path(smoke_run["run"]), "m2l")
    mixture = load_module(resolve_checkpoint_path(l2m_run), "l2m")
    tokens = load_module(resolve_checkpoint_path(tokens_run), "l2m")
    names = [generator_label(tokens, tokens_run), generator_label(mixture, l2m_run)]
    assert names == ["motion tokens (l2m_tokens)", "mixture density (l2m)"]
    service = DemoService(dict(zip(names, (tokens, mixture), strict=True)), m2l, workdir=tmp_path, fps=2.0)
    assert service.default_generator == names[0] and service.l2m is tokens
    by_default = service.generate("a person walks forward", width=2, seed=0)
    chosen = service.generate("a person walks forward", width=2, seed=0, generator=names[1])
    assert by_default.generator == names[0] and chosen.generator == names[1]
    assert len(by_default.motions) == len(chosen.motions) == 2
    assert all(isinstance(m.description, str) for m in by_default.motions + chosen.motions)  # both round trips
    wrong = service.generate("a person walks forward", generator="gpt")
    assert wrong.motions == [] and "No generator named 'gpt'" in wrong.message and names[1] in wrong.message
