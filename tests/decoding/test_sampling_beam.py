import pytest
import torch
from helpers import assert_sampled_beams_agree
from oracles import sampling_beam_search_reference

from m2l_l2m.data.mmm import format_mmm, parse_mmm
from m2l_l2m.decoding import generate
from m2l_l2m.decoding.config import MotionGenerationConfig
from m2l_l2m.decoding.generate import beam_generate, to_mmm
from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion
from m2l_l2m.models.mdn import joint_log_likelihood


def _model(seed: int) -> LanguageToMotion:
    torch.manual_seed(seed)
    model = LanguageToMotion(L2MConfig(vocab_size=12, decoder_units=16, encoder_units=8, components=3))
    with torch.no_grad():
        model.decoder.head.linear.bias[-1] = 1.0  # mostly active, sometimes ends
    return model.eval()


def _words(b: int = 3):
    g = torch.Generator().manual_seed(7)
    return torch.randint(4, 12, (b, 5), generator=g), torch.tensor([5, 3, 4][:b])


def test_batched_equals_per_example_and_is_seeded():
    model = _model(0)
    words, lengths = _words()
    cfg = MotionGenerationConfig(width=3, samples=4, max_length=12, seed=1)
    a = beam_generate(model, words, lengths, cfg)
    b = beam_generate(model, words, lengths, cfg, search=sampling_beam_search_reference)
    assert_sampled_beams_agree(a, b)
    assert int(a.lengths.max()) <= min(a.frames.shape[2], b.frames.shape[2])
    assert a.finished.any()  # some hypotheses ended by sampling the flag off
    again = beam_generate(model, words, lengths, cfg)
    assert torch.equal(a.frames, again.frames)
    other = beam_generate(model, words, lengths, cfg.replace(seed=2))
    assert not torch.equal(a.frames, other.frames)


def test_finished_hypotheses_are_set_aside_not_overtaken():
    # a model whose frames have high density (small scales): live hypotheses gain at every step, so a
    # finished one kept in the beam would always be pushed out and nothing would ever end
    model = _model(2)
    with torch.no_grad():
        model.decoder.head.linear.bias[3 + 3 * 44 : 3 + 6 * 44] = -8.0  # tiny scales
        model.decoder.head.linear.bias[-1] = 0.0  # flag off half the time
    words, lengths = _words()
    r = beam_generate(model, words, lengths, MotionGenerationConfig(width=3, samples=4, max_length=30))
    assert r.finished.all() and (r.lengths < 30).all()


def test_results_are_sorted_flagged_and_ended():
    model = _model(1)
    words, lengths = _words()
    r = beam_generate(model, words, lengths, MotionGenerationConfig(width=4, samples=5, max_length=10))
    assert r.frames.shape[:2] == (3, 4) and r.frames.shape[-1] == 45
    assert (r.scores[:, :-1] >= r.scores[:, 1:]).all()
    for i in range(3):
        for k in range(4):
            n = int(r.lengths[i, k])
            assert r.frames[i, k, :n, -1].eq(1).all() and r.frames[i, k, n:].eq(0).all()
            assert bool(r.finished[i, k]) or n == 10


def test_export_to_mmm_at_100_hz_reads_back():
    joints = torch.linspace(0, 1, 5)[:, None].repeat(1, 44).numpy()
    motion = to_mmm(joints, [f"j{i}_joint" for i in range(44)])
    assert motion.num_frames == 41 and motion.timesteps[-1] == 0.4
    assert abs(float(motion.joint_angles[5, 0]) - 0.125) < 1e-6  # halfway between 10 Hz frames 0 and 1
    back = parse_mmm(format_mmm(motion))
    assert back.joint_angles.shape == (41, 44) and abs(back.frame_rate - 100.0) < 1e-6


def test_the_product_likelihood_generates_what_the_direct_one_does(monkeypatch: pytest.MonkeyPatch):
    model = _model(4)
    with torch.no_grad():
        model.decoder.head.linear.bias[-1] = 3.0  # longer motions: more steps to agree on
    words, lengths = _words()
    cfg = MotionGenerationConfig(width=3, samples=6, max_length=20, seed=3)
    a = beam_generate(model, words, lengths, cfg)
    # the direct likelihood: element-wise over samples x components x joints
    direct = lambda params, x: joint_log_likelihood(params.unsqueeze(1), x)  # noqa: E731
    monkeypatch.setattr(generate, "samples_log_likelihood", direct)
    b = beam_generate(model, words, lengths, cfg)
    assert torch.equal(a.frames, b.frames) and torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-4, rtol=1e-5)
    assert a.finished.any() and int(a.lengths.max()) > 5


@pytest.mark.parametrize(
    ("values", "message"),
    [({"end": "fast"}, "model.generation.end must be one of flag, flag_per_hypothesis, duration, got 'fast'"),
     ({"samples": 0}, "model.generation.samples must be an integer >= 1, got 0"),
     ({"temperature": 0.0}, "model.generation.temperature must be a number > 0.0"),
     ({"shared_noise": "yes"}, "model.generation.shared_noise must be true or false"),
     ({"widht": 3}, "unknown model.generation key.s. widht")],
)  # fmt: skip
def test_a_bad_generation_setting_is_refused_naming_the_key(values: dict, message: str):
    with pytest.raises(ValueError, match=message):
        MotionGenerationConfig.from_dict(values)


def test_a_duration_end_without_a_duration_head_is_refused():
    words, lengths = _words()
    with pytest.raises(ValueError, match="needs a model with a duration head"):
        beam_generate(_model(0), words, lengths, MotionGenerationConfig(end="duration"))
