import filecmp
import json
from pathlib import Path

import numpy as np
import pytest

from m2l_l2m.data.joints import JOINT_LIMITS
from m2l_l2m.data.kitml import read_release
from m2l_l2m.data.synthetic import KINDS, PRESETS, attributes, generate_release, semantic_accuracy
from m2l_l2m.data.synthetic.animate import animate
from m2l_l2m.data.synthetic.language import add_noise, clean_description
from m2l_l2m.data.synthetic.release import motion_ids, record_rng, record_spec
from m2l_l2m.data.synthetic.spec import KIND_DIRECTIONS, KIND_SIDES, MotionSpec
from m2l_l2m.data.text import normalize, spelling_corrections


def test_same_seed_same_bytes_other_seed_other_bytes(tiny_release: Path, tmp_path: Path):
    again = generate_release("tiny", 0, tmp_path / "again")
    names = sorted(p.name for p in tiny_release.iterdir())
    assert names == sorted(p.name for p in again.iterdir())
    match, mismatch, errors = filecmp.cmpfiles(tiny_release, again, names, shallow=False)
    assert (mismatch, errors) == ([], [])
    other = generate_release("tiny", 1, tmp_path / "other")
    first_other = sorted(other.iterdir())[0]
    first_same_name = tiny_release / first_other.name
    assert not first_same_name.exists() or first_same_name.read_bytes() != first_other.read_bytes()


@pytest.mark.slow
def test_zip_is_deterministic_and_reads_like_the_folder(tiny_release: Path, tmp_path: Path):
    a = generate_release("tiny", 0, tmp_path / "a" / "corpus", as_zip=True)
    b = generate_release("tiny", 0, tmp_path / "b" / "corpus.zip", as_zip=True)
    assert a.name == "corpus.zip" and a.read_bytes() == b.read_bytes()
    from_zip, from_folder = read_release(a).records, read_release(tiny_release).records
    assert [r.id for r in from_zip] == [r.id for r in from_folder]
    np.testing.assert_array_equal(from_zip[5].motion.joint_angles, from_folder[5].motion.joint_angles)


def test_release_layout_ids_and_meta_schema(tiny_release: Path):
    files = sorted(p.name for p in tiny_release.iterdir())
    assert len(files) == 3 * PRESETS["tiny"].motions
    ids = motion_ids(PRESETS["tiny"], 0)
    assert all(len(i) == 5 and i.isdigit() for i in ids)
    assert np.diff([int(i) for i in ids]).max() > 1  # not consecutive
    meta = json.loads((tiny_release / f"{ids[0]}_meta.json").read_text())
    assert set(meta) >= {
        "motion_annotation_tool",
        "source",
        "nb_annotations",
        "annotation_perplexities",
        "synthetic",
    }
    assert set(meta["motion_annotation_tool"]) == {"id", "annotation_ids"}
    assert meta["source"]["database"]["identifier"] in ("kit", "cmu")
    assert len(meta["annotation_perplexities"]) == meta["nb_annotations"]
    assert meta["synthetic"]["kind"] in KINDS


def test_corpus_reads_back_without_errors_with_expected_counts(tiny_release: Path):
    release = read_release(tiny_release)
    assert release.skipped == []
    assert len(release.records) == PRESETS["tiny"].motions
    unannotated = [r for r in release.records if not r.annotations]
    long = [r for r in release.records if r.motion.duration >= 30]
    assert 1 <= len(unannotated) <= 10
    assert len(long) >= 1
    durations = [r.motion.duration for r in release.records]
    assert min(durations) < 5 and max(durations) <= 36
    for r in release.records:
        assert len(r.annotations) <= 4
        assert r.meta["nb_annotations"] == len(r.annotations)
        assert r.motion.frame_rate == pytest.approx(100.0)
        assert r.motion.missing_joints() == []


def test_joint_values_are_finite_and_inside_the_limits(tiny_release: Path):
    lower = np.array([lo for lo, _ in JOINT_LIMITS])
    upper = np.array([hi for _, hi in JOINT_LIMITS])
    for r in read_release(tiny_release).records:
        q = r.motion.joint_angles
        assert np.isfinite(q).all() and np.isfinite(r.motion.root_position).all()
        assert (q >= lower).all() and (q <= upper).all(), r.id


def test_every_kind_appears_in_small():
    preset = PRESETS["small"]
    kinds = {record_spec(preset, 0, i).kind for i in range(preset.motions)}
    assert kinds == set(KINDS)
    assert len(KINDS) >= 12


def _features(spec_index: int) -> tuple[np.ndarray, str]:
    rng = record_rng(0, spec_index)
    spec = MotionSpec.sample(rng, PRESETS["small"].p_long)
    q = animate(spec, rng).joint_angles
    return np.concatenate([q.mean(0), q.std(0), q.min(0), q.max(0)]), spec.kind


def test_kinds_are_separable_from_the_motion_alone():
    from sklearn.ensemble import RandomForestClassifier

    data = [_features(i) for i in range(PRESETS["small"].motions)]
    x = np.stack([d[0] for d in data])
    y = np.array([d[1] for d in data])
    clf = RandomForestClassifier(n_estimators=100, random_state=0).fit(x[:400], y[:400])
    accuracy = (clf.predict(x[400:]) == y[400:]).mean()
    assert accuracy > 0.8  # chance is below 0.2


def test_gait_moves_legs_in_antiphase_and_arms_opposite():
    rng = np.random.default_rng(3)
    spec = MotionSpec("walk", None, "forward", "normal", None, MotionSpec.sample(rng).subject)
    m = animate(spec, rng)
    lh, rh = m.joint_angles[:, m.joint_index("LHx")], m.joint_angles[:, m.joint_index("RHx")]
    ls = m.joint_angles[:, m.joint_index("LSx")]
    assert np.corrcoef(lh, rh)[0, 1] < -0.5
    assert np.corrcoef(lh, ls)[0, 1] < -0.5 < 0.5 < np.corrcoef(rh, ls)[0, 1]
    travelled = np.linalg.norm(m.root_position[-1, :2] - m.root_position[0, :2])
    assert travelled > 500  # mm


def test_motion_starts_and_ends_at_rest():
    rng = np.random.default_rng(5)
    spec = MotionSpec("squat", None, None, "normal", 3, MotionSpec.sample(rng).subject)
    q = animate(spec, rng).joint_angles
    knee = q[:, 20]  # LKx
    assert abs(knee[0] - knee[-1]) < 0.1 and knee.min() < -1.0
    assert np.abs(np.diff(q, axis=0)).max() < 0.2  # smooth at 100 Hz


def test_attributes_recover_the_generators_parameters_from_clean_sentences():
    rng = np.random.default_rng(0)
    for _ in range(400):
        spec = MotionSpec.sample(rng)
        sentence = clean_description(spec, rng, full=True)
        assert attributes(sentence) == spec.attributes(), sentence


def test_attributes_leave_unnamed_parameters_unknown():
    assert attributes("a person walks") == {"kind": "walk", "side": None, "direction": None, "speed": None,
                                            "count": None}  # fmt: skip
    assert attributes("The subject kicks with the RIGTH leg three times!")["side"] == "right"
    assert attributes("someone turns to the left")["direction"] == "left"
    assert attributes("A human is jogging in a circle fast")["direction"] == "circle"
    assert attributes("a person does something")["kind"] is None


def test_noise_is_undone_by_the_normaliser():
    rng = np.random.default_rng(1)
    noisy_seen = misspelled_seen = 0
    for _ in range(500):
        spec = MotionSpec.sample(rng)
        clean = clean_description(spec, rng)
        noisy = add_noise(clean, rng)
        noisy_seen += noisy != clean
        misspelled_seen += any(w in spelling_corrections() for w in noisy.lower().split())
        assert normalize(noisy) == normalize(clean)
    assert noisy_seen > 300 and misspelled_seen > 30


def test_semantic_accuracy_scores_named_attributes_only():
    truths = [{"kind": "wave", "side": "left", "direction": None, "count": 2, "speed": "fast"},
              {"kind": "walk", "side": None, "direction": "forward", "count": None, "speed": "slow"}]  # fmt: skip
    result = semantic_accuracy(["a person waves with the right hand twice", "a person walks forward"], truths)
    assert result["kind"] == 1.0
    assert result["side"] == 0.0 and result["side_named"] == 1
    assert result["count"] == 1.0 and result["direction"] == 1.0
    assert result["speed"] is None and result["speed_named"] == 0
    with pytest.raises(ValueError):
        semantic_accuracy(["a"], [])


def test_spec_parameters_belong_to_their_kind():
    rng = np.random.default_rng(2)
    for _ in range(300):
        s = MotionSpec.sample(rng)
        assert (s.side is None) == (s.kind not in KIND_SIDES)
        assert (s.direction is None) == (s.kind not in KIND_DIRECTIONS)
        assert s.count is None or 1 <= s.count <= 5


def test_bad_arguments_and_non_empty_folder(tmp_path: Path):
    with pytest.raises(ValueError, match="unknown preset 'huge'"):
        generate_release("huge", 0, tmp_path / "x")
    with pytest.raises(ValueError, match="non-negative"):
        generate_release("tiny", -1, tmp_path / "x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="--force"):
        generate_release("tiny", 0, tmp_path / "full")
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine"
    out = generate_release("tiny", 0, tmp_path / "full", force=True)
    assert not (out / "keep.txt").exists()


def test_preset_lengths_are_the_generated_motions_lengths_without_drawing_them():
    from m2l_l2m.data.mmm import parse_mmm
    from m2l_l2m.data.synthetic.release import PRESETS, generate_record, motion_frames_of, motion_ids, preset_lengths

    preset = PRESETS["tiny"]
    ids = motion_ids(preset, 0)
    for index in range(4):
        mmm = generate_record(preset, 0, index, ids[index])[0]
        assert parse_mmm(mmm.data).num_frames == motion_frames_of(preset, 0, index)[1]
    lengths = preset_lengths("tiny", 0)
    frames = {motion_frames_of(preset, 0, i)[1] for i in range(preset.motions)}
    assert {f for f, _ in lengths} <= frames and all(2 <= w <= 30 for _, w in lengths)
    assert len(lengths) > preset.motions  # about 2.2 annotations per annotated motion
    assert preset_lengths("tiny", 0) == lengths


def _joint_summary(kind: str, direction: str, seed: int) -> tuple[np.ndarray, float]:
    """Per joint the mean and standard deviation of one generated motion's angles (no root), and how
    far its root turned (rad)."""
    rng = np.random.default_rng(seed)
    subject = MotionSpec.sample(rng).subject
    m = animate(MotionSpec(kind, None, direction, str(rng.choice(["slow", "normal", "fast"])),
                           1 if kind == "jump" else None, subject), rng)  # fmt: skip
    q = m.joint_angles
    return np.concatenate([q.mean(0), q.std(0)]), float(m.root_rotation[-1, 2] - m.root_rotation[0, 2])


@pytest.mark.parametrize(
    ("kind", "directions"),
    [("walk", ("left", "right")), ("jog", ("left", "right")), ("jump", ("forward", "backward")), ("walk", ("circle",))],
)
def test_directions_are_told_apart_by_the_joint_angles_alone(kind, directions):
    """Generator version 3: a sidestep leads with the leg on its side and leans into it, a jump
    backwards keeps the arms low and leans back, a circle leans inwards: a classifier of the joint
    angles alone (no root) names the direction (for circles: the sense of turning) of held-out motions."""
    from sklearn.linear_model import LogisticRegression

    rows = [(*_joint_summary(kind, d, 1000 * i + j), d) for i in range(120 // len(directions))
            for j, d in enumerate(directions)]  # fmt: skip
    x = np.stack([summary for summary, _, _ in rows])
    y = np.array([d if len(directions) > 1 else ("left" if turned > 0 else "right") for _, turned, d in rows])
    assert len(set(y)) == 2  # circles of both senses were drawn
    clf = LogisticRegression(max_iter=5000).fit(x[:80], y[:80])
    assert (clf.predict(x[80:]) == y[80:]).mean() >= 0.9
