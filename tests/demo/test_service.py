"""The demo's answers without the page: ranked motions and descriptions, and messages for bad input."""

from __future__ import annotations

from pathlib import Path

from helpers import REAL_MMM

from m2l_l2m.data.mmm import read_mmm
from m2l_l2m.demo import service as service_module


def test_generate_gives_ranked_animated_motions_with_round_trip_descriptions(demo_service):
    answer = demo_service.generate("a person walks forward", width=3, seed=1)
    assert answer.message == "" and answer.unknown_words == []
    assert [m.rank for m in answer.motions] == [1, 2, 3]
    scores = [m.log_likelihood for m in answer.motions]
    assert scores == sorted(scores, reverse=True)
    for m in answer.motions:
        assert m.animation.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
        assert read_mmm(m.mmm).num_frames == round(m.seconds * 10 - 1) * 10 + 1  # 10 Hz steps, 100 Hz file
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
