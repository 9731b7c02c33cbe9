"""Motions of several steps: the generator, their captions read back in order, the held-out
orders kept out of training, and the corpora of one action per motion unchanged."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from m2l_l2m.data.synthetic.animate import FPS
from m2l_l2m.data.synthetic.animate_steps import animate_steps
from m2l_l2m.data.synthetic.language import describe_steps, read_steps, step_accuracy, steps_in_order
from m2l_l2m.data.synthetic.release import PRESETS, default_release_dir, generate_release
from m2l_l2m.data.synthetic.spec import KINDS, MotionSpec, Subject
from m2l_l2m.data.synthetic.steps import HELD_OUT_PAIRS, HELD_OUT_TRIPLES, TURN_AROUND, is_held_out, sample_steps

SUBJECT = Subject(height=1.75, mass=70.0, amplitude=1.0, tempo=1.0, noise=0.0)


def _spec(kind: str, direction: str | None = None, count: int | None = None) -> MotionSpec:
    return MotionSpec(kind, None, direction, "normal", count, SUBJECT)


@pytest.fixture(scope="module")
def tiny_steps(tmp_path_factory) -> Path:
    return generate_release("tiny_steps", 0, tmp_path_factory.mktemp("steps") / "tiny_steps")


def test_walk_turn_around_walk_comes_back_along_its_path():
    steps = [_spec("walk", "forward"), _spec("turn", "left"), _spec("walk", "forward")]
    motion, spans = animate_steps(steps, np.random.default_rng(0), [None, TURN_AROUND, None])
    (a0, a1), (t0, t1), (b0, b1) = spans
    assert a0 < a1 <= t1 and t0 < t1 <= b1 and b0 < b1 <= motion.num_frames
    assert t0 < a1 and b0 < t1  # each step blends into the next over its ramp
    yaw = motion.root_rotation[:, 2]
    assert abs(abs(yaw[-1] - yaw[0]) - np.pi) < 1e-3  # the heading carried on, half a turn later
    xy = motion.root_position[:, :2]
    out, back = xy[a1] - xy[a0], xy[b1 - 1] - xy[b0]
    assert np.linalg.norm(out) > 500 and np.linalg.norm(back) > 500
    assert np.dot(out, back) < 0  # the second walk goes back the way the first came
    assert np.abs(np.diff(motion.joint_angles, axis=0)).max() < 0.2  # no jump at the joins (rad per 10 ms)


def test_a_sequence_has_2_or_3_steps_of_one_subject_and_never_a_kind_twice_in_a_row():
    rng = np.random.default_rng(1)
    counts = []
    for _ in range(200):
        first = MotionSpec.sample(rng)
        steps, angles = sample_steps(first, rng)
        counts.append(len(steps))
        assert all(s.subject == first.subject and not s.long for s in steps)
        assert all(a.kind != b.kind for a, b in zip(steps, steps[1:]))
        assert all((angle is not None) == (s.kind == "turn") for s, angle in zip(steps, angles))
    assert set(counts) == {2, 3} and 0.55 < counts.count(2) / len(counts) < 0.85


def test_captions_join_the_steps_as_annotators_do_and_read_back_in_order():
    rng = np.random.default_rng(2)
    texts, hits = [], 0
    for _ in range(300):
        steps, angles = sample_steps(MotionSpec.sample(rng), rng)
        text = describe_steps(steps, rng, angles)
        texts.append(text.lower())
        hits += steps_in_order(text, [s.attributes() for s in steps])
    assert hits == 300
    joined = " | ".join(texts)
    for connective in ("and then", ", then", "first", "afterwards", "after ", "finally", "turns around"):
        assert connective in joined, connective


def test_read_steps_reads_each_steps_own_parameters():
    steps = read_steps("A person waves with his left hand twice, then walks backwards slowly and finally turns right.")
    assert [(s["kind"], s["side"], s["direction"], s["count"], s["speed"]) for s in steps] == [
        ("wave", "left", None, 2, None),
        ("walk", None, "backward", None, "slow"),
        ("turn", None, "right", None, None),
    ]
    assert [s["kind"] for s in read_steps("after jumping forward, someone kicks a ball")] == ["jump", "kick"]
    assert read_steps("a person stands still") == []


def test_step_accuracy_counts_seen_and_held_out_orders_apart():
    truths = [{"kind": "walk+turn", "steps": [{"kind": "walk"}, {"kind": "turn"}], "held_out": False},
              {"kind": "walk+wave", "steps": [{"kind": "walk"}, {"kind": "wave"}], "held_out": True},
              {"kind": "wave"}]  # fmt: skip
    texts = ["a man walks and then turns left", "a man waves and then walks", "a man waves"]
    assert step_accuracy(texts, truths) == {"seen": {"n": 1, "in_order": 1.0, "both_kinds": 1.0},
                                            "held_out": {"n": 1, "in_order": 0.0, "both_kinds": 1.0}}  # fmt: skip


def test_held_out_orders_are_pairs_and_triples_whose_reverse_and_pairs_stay_seen():
    assert is_held_out(["walk", "wave"]) and not is_held_out(["wave", "walk"])
    assert is_held_out(["jump", "walk", "wave"])  # contains a held-out pair
    for triple in HELD_OUT_TRIPLES:
        assert is_held_out(triple) and not any(p in HELD_OUT_PAIRS for p in zip(triple, triple[1:]))
    assert not any((b, a) in HELD_OUT_PAIRS for a, b in HELD_OUT_PAIRS)


def test_a_steps_release_records_each_step_and_keeps_held_out_orders_in_test(tiny_steps: Path, tmp_path: Path):
    from m2l_l2m.data.corpus import CorpusConfig, build_corpus

    metas = {p.name[:5]: json.loads(p.read_text())["synthetic"] for p in sorted(tiny_steps.glob("*_meta.json"))}
    several = {m: t for m, t in metas.items() if "steps" in t}
    assert 0.15 < len(several) / len(metas) < 0.45
    for truth in several.values():
        assert truth["kind"] == "+".join(s["kind"] for s in truth["steps"]) and truth["side"] is None
        spans = [s["span"] for s in truth["steps"]]
        assert all(a < b for a, b in spans) and all(x[0] < y[0] for x, y in zip(spans, spans[1:]))
        assert spans[-1][1] <= round(truth["duration"] * FPS) + 1
        assert truth["held_out"] == is_held_out([s["kind"] for s in truth["steps"]])
    corpus = build_corpus(CorpusConfig(path=str(tiny_steps)))
    held = {m for m, t in several.items() if t["held_out"]}
    test = {corpus.motion_ids[i] for i in corpus.splits["test"]}
    trained = {corpus.motion_ids[i] for split in ("train", "val") for i in corpus.splits[split]}
    assert held and held <= test and not held & trained


def test_the_corpora_of_one_action_per_motion_are_unchanged(tiny_release: Path):
    assert PRESETS["tiny"].p_sequence == 0 and PRESETS["tiny_steps"].p_sequence == 0.3
    assert default_release_dir("small", 0).name == "synthetic-small-seed0-2b96085b"  # the folder before sequences
    assert all("steps" not in json.loads(p.read_text())["synthetic"] for p in tiny_release.glob("*_meta.json"))


@pytest.mark.slow
def test_repeat_steps_repeats_the_training_motions_of_several_steps_only(tiny_steps: Path):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.errors import ConfigError

    def train_ids(repeat: int) -> list[str]:
        dm = MotionLanguageDataModule(source="kitml", path=str(tiny_steps), cache_dir=None, repeat_steps=repeat)
        dm.setup()
        data = dm.dataset("train", "train")
        return [dm.corpus.motion_ids[m] for m, _, _, _ in data.items], dm

    once, dm = train_ids(1)
    thrice, _ = train_ids(3)
    several = {dm.corpus.motion_ids[i] for i in dm.corpus.splits["train"]
               if dm.corpus.meta[i]["synthetic"].get("steps")}  # fmt: skip
    assert several and len(thrice) > len(once)
    for motion_id in set(once):
        assert thrice.count(motion_id) == once.count(motion_id) * (3 if motion_id in several else 1)
    with pytest.raises(ConfigError, match="repeat_steps"):
        MotionLanguageDataModule(source="kitml", path=str(tiny_steps), repeat_steps=0)


@pytest.mark.slow
def test_step_clauses_add_each_step_with_the_clause_that_names_it(tiny_steps: Path):
    from m2l_l2m.data.clauses import split_clauses
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.data.motion import downsampled_length
    from m2l_l2m.data.step_clauses import step_bounds

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_steps), cache_dir=None, step_clauses=True)
    dm.setup()
    plain = MotionLanguageDataModule(source="kitml", path=str(tiny_steps), cache_dir=None)
    plain.setup()
    data, base = dm.dataset("train", "train"), plain.dataset("train", "train")
    steps = data.steps
    assert len(data) == len(base) + len(steps) and len(steps) > 0
    assert data.motion_lengths()[: len(base)] == base.motion_lengths()
    c = dm.corpus
    for k, (m, start, end, clause, offset, kind) in enumerate(steps.items[:: len(dm.train_offsets)]):
        spans = [s["span"] for s in c.meta[m]["synthetic"]["steps"]]
        bounds = step_bounds(spans, c.joints[m].shape[0])
        assert (start, end) in bounds
        assert KINDS[kind] == c.meta[m]["synthetic"]["steps"][bounds.index((start, end))]["kind"]
        example = data[len(base) + k * len(dm.train_offsets)]
        assert example.motion.shape[0] == downsampled_length(end - start, dm.factor, offset)
        assert example.frame_kinds == (kind,) * example.motion.shape[0]  # the step's kind throughout
        cut = {" ".join(x) for a in c.annotations[m] for x in split_clauses(a.split(), dm.clause_openers())}
        assert example.text == steps.clauses[clause] and example.text in cut
    several = sum(len(c.annotations[i]) for i in c.splits["train"] if c.meta[i]["synthetic"].get("steps"))
    assert steps.skipped < several  # the captions cut into their steps are most of them


def test_step_bounds_give_the_first_step_the_start_and_the_last_the_end():
    from m2l_l2m.data.step_clauses import step_bounds

    assert step_bounds([[10, 40], [30, 70], [65, 90]], 100) == [(0, 40), (30, 70), (65, 100)]
    with pytest.raises(ValueError, match="step 1's span"):
        step_bounds([[10, 40], [30, 120]], 100)


def test_every_frame_gets_its_step_s_kind():
    from m2l_l2m.data.datasets import KIND_INDEX, Collator, Example, frame_kind_ids

    steps = {"synthetic": {"kind": "walk+turn", "steps": [{"kind": "walk", "span": [0, 62]},
                                                          {"kind": "turn", "span": [55, 120]}]}}  # fmt: skip
    walk, turn = KIND_INDEX["walk"], KIND_INDEX["turn"]
    # down-sampled by 10 from offset 5: the turn starts at round((55 - 5) / 10) = frame 5
    assert frame_kind_ids(steps, 10, 5, 12) == (walk,) * 5 + (turn,) * 7
    assert frame_kind_ids({"synthetic": {"kind": "squat"}}, 10, 0, 3) == (KIND_INDEX["squat"],) * 3
    assert frame_kind_ids({"synthetic": {"kind": "juggle"}}, 10, 0, 2) == (-1, -1)
    assert frame_kind_ids({}, 10, 0, 4) == ()  # KIT-ML: no kinds
    examples = [Example(torch.zeros(3, 2), [1, 2], "a", ["x"], "x", frame_kinds=(walk,) * 3),
                Example(torch.zeros(5, 2), [1, 2], "b", ["x"], "x")]  # fmt: skip
    assert Collator()(examples).frame_kinds.tolist() == [[walk] * 3 + [-1, -1], [-1] * 5]
    assert Collator()(examples[1:]).frame_kinds is None
