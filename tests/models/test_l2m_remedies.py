"""The exposure-bias remedies of language to motion that stay: steps of r frames, no previous-step
input, the duration and progress inputs, and the mixture's temperature at generation."""

import pytest
import torch
from oracles import sampling_beam_search_reference

from m2l_l2m.decoding.config import MotionGenerationConfig
from m2l_l2m.decoding.generate import beam_generate
from m2l_l2m.models.l2m import L2MConfig, LanguageToMotion
from m2l_l2m.models.mdn import MixtureParams, component_log_densities, mdn_loss, tempered
from m2l_l2m.models.steps import frame_joint_mask, frames_to_steps, steps_to_frames


def _frames(lengths: list[int], steps: int, joints: int = 2) -> torch.Tensor:
    """Frames [B, steps, J+1] whose joint values encode (row, time, joint); flag 1 while active."""
    b = len(lengths)
    x = torch.zeros(b, steps, joints + 1)
    for i, n in enumerate(lengths):
        for t in range(n):
            x[i, t, :joints] = torch.tensor([100 * i + 10 * t + j for j in range(joints)], dtype=torch.float)
            x[i, t, -1] = 1
    return x


def test_frames_group_into_steps_of_r_and_back():
    frames = _frames([5, 2], 5)
    steps, lengths = frames_to_steps(frames, torch.tensor([5, 2]), 2)
    assert steps.shape == (2, 3, 5) and lengths.tolist() == [3, 1]
    assert steps[0, 1].tolist() == [20, 21, 30, 31, 1]  # frames 2 and 3, then the step's flag
    assert steps[0, 2].tolist() == [40, 41, 0, 0, 1]  # the last step ends inside: zeros after the end
    assert steps[1, 1].tolist() == [0, 0, 0, 0, 0]
    back, back_lengths = steps_to_frames(steps, lengths, 2)
    assert back_lengths.tolist() == [6, 2]  # generated lengths are multiples of r
    assert torch.equal(back[:, :5, :-1], frames[..., :-1])
    assert back[0, :, -1].tolist() == [1] * 6 and back[1, :, -1].tolist() == [1, 1, 0, 0, 0, 0]


def test_reduction_one_is_the_identity():
    frames = _frames([3], 4)
    steps, lengths = frames_to_steps(frames, torch.tensor([3]), 1)
    assert steps is frames and lengths.tolist() == [3]


def test_joint_mask_keeps_only_real_frames_of_each_step():
    mask = frame_joint_mask(torch.tensor([3]), groups=3, r=2, joints=2)
    assert mask[0].tolist() == [[1, 1, 1, 1], [1, 1, 0, 0], [0, 0, 0, 0]]


def test_masked_density_is_the_marginal_over_the_kept_dimensions():
    torch.manual_seed(0)
    params = MixtureParams(torch.log_softmax(torch.randn(3), -1), torch.randn(3, 4), torch.rand(3, 4) + 0.5,
                           torch.zeros(()))  # fmt: skip
    x = torch.randn(4)
    masked = component_log_densities(params, x, torch.tensor([1, 1, 0, 0]))
    kept = MixtureParams(params.log_weights, params.means[:, :2], params.scales[:, :2], params.active_logit)
    torch.testing.assert_close(masked, component_log_densities(kept, x[:2]))


def test_joint_loss_of_steps_is_per_real_frame():
    """The r = 2 loss of a motion equals the r = 1 loss when each step's mixture is the product of
    its frames' (one component, so that exact and factorised agree)."""
    torch.manual_seed(1)
    frames = torch.randn(1, 3, 3)
    frames[..., -1] = 1
    means, scales = torch.randn(1, 4, 1, 2), torch.rand(1, 4, 1, 2) + 0.5  # frames 0..3 (3 = terminal)
    one = MixtureParams(torch.zeros(1, 4, 1), means, scales, torch.zeros(1, 4))
    targets = torch.cat([frames, torch.zeros(1, 1, 3)], 1)
    t = torch.arange(4)[None]
    loss1, _ = mdn_loss(one, targets, t < 3, t <= 3, "exact")
    steps, _ = frames_to_steps(frames, torch.tensor([3]), 2)
    step_means = torch.cat([means, torch.zeros(1, 2, 1, 2)], 1).reshape(1, 3, 1, 4)  # frames 2t, 2t+1
    step_scales = torch.cat([scales, torch.ones(1, 2, 1, 2)], 1).reshape(1, 3, 1, 4)
    two = MixtureParams(torch.zeros(1, 3, 1), step_means, step_scales, torch.zeros(1, 3))
    step_targets = torch.cat([steps, torch.zeros(1, 1, 5)], 1)
    mask = frame_joint_mask(torch.tensor([3]), 3, 2, 2)
    loss2, _ = mdn_loss(two, step_targets, mask, torch.arange(3)[None] <= 2, "exact", frames_per_step=2)
    torch.testing.assert_close(loss1, loss2)


def test_temperature_sharpens_weights_and_scales():
    params = MixtureParams(torch.log(torch.tensor([0.8, 0.2])), torch.zeros(2, 1), torch.ones(2, 1), torch.zeros(()))
    assert tempered(params, 1.0) is params
    half = tempered(params, 0.5)
    torch.testing.assert_close(half.log_weights.exp(), torch.tensor([0.64, 0.04]) / 0.68)
    torch.testing.assert_close(half.scales, torch.full((2, 1), 0.5))
    with pytest.raises(ValueError, match="temperature must be positive"):
        tempered(params, 0.0)
    shrunk = tempered(params, 1.0, sigma_scale=0.25)
    torch.testing.assert_close(shrunk.log_weights, params.log_weights)
    torch.testing.assert_close(shrunk.scales, torch.full((2, 1), 0.25))
    with pytest.raises(ValueError, match="sigma_scale must be positive"):
        tempered(params, 1.0, 0.0)


@pytest.mark.parametrize(
    ("options", "match"),
    [({"reduction": 0}, "reduction must be >= 1"), ({"progress_input": True}, "progress_input needs")],
)  # fmt: skip
def test_bad_options_are_clear_errors(options, match):
    with pytest.raises(ValueError, match=match):
        L2MConfig(vocab_size=10, **options)


def _model(**options) -> LanguageToMotion:
    torch.manual_seed(3)
    cfg = L2MConfig(vocab_size=12, encoder_units=6, embedding_size=6, decoder_layers=2, decoder_units=12,
                    components=3, **options)  # fmt: skip
    return LanguageToMotion(cfg).eval()


@pytest.mark.parametrize("options", [{"reduction": 3}, {"reduction": 2, "feed_previous": False},
                                     {"duration_head": True, "progress_input": True, "reduction": 2}])  # fmt: skip
def test_generation_with_remedies_is_seeded_and_batching_free(options):
    model = _model(**options)
    words, lengths = torch.randint(4, 12, (3, 5)), torch.tensor([5, 4, 3])
    cfg = MotionGenerationConfig(width=3, samples=4, max_length=12, seed=1)
    a = beam_generate(model, words, lengths, cfg)
    b = beam_generate(model, words, lengths, cfg, search=sampling_beam_search_reference)
    assert torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-4, rtol=1e-5)
    r = model.cfg.reduction
    assert (a.lengths % r == 0).all() and int(a.lengths.max()) <= 12 + r - 1
    assert a.frames.shape[-1] == 45 and a.frames.shape[2] % r == 0
    assert torch.equal(a.frames, beam_generate(model, words, lengths, cfg).frames)


def test_without_feedback_the_previous_step_is_zeros():
    model = _model(feed_previous=False)
    steps = torch.randn(2, 45)
    assert torch.equal(model.decoder.previous(steps), torch.zeros(2, 45))
    assert torch.equal(_model().decoder.previous(steps), steps)


def test_length_normalised_ranking_sorts_by_score_per_frame():
    from m2l_l2m.decoding.generate import rank_per_frame
    from m2l_l2m.decoding.sampling_beam_search import SampledBeamResult

    frames = torch.arange(3.0)[None, :, None, None].expand(1, 3, 4, 2).clone()  # result k is filled with k
    result = SampledBeamResult(frames, torch.tensor([[4, 1, 2]]), torch.tensor([[8.0, 3.0, 5.0]]),
                               torch.tensor([[True, False, True]]))  # fmt: skip
    ranked = rank_per_frame(result)  # per frame: 2.0, 3.0, 2.5
    assert ranked.scores.tolist() == [[3.0, 5.0, 8.0]] and ranked.lengths.tolist() == [[1, 2, 4]]
    assert ranked.frames[0, :, 0, 0].tolist() == [1.0, 2.0, 0.0] and ranked.finished.tolist() == [[False, True, True]]


def test_progress_features_and_their_requirement():
    from m2l_l2m.models.phases import progress_features

    out = progress_features(torch.tensor([0.0, 2.0, 4.0]), torch.tensor([4.0, 4.0, 4.0]))
    assert out.tolist() == [[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]]
    with pytest.raises(ValueError, match="progress_input needs model.net.duration_head"):
        L2MConfig(vocab_size=10, progress_input=True)


def test_duration_end_stops_at_the_predicted_length():
    model = _model(duration_head=True, progress_input=True, reduction=2)
    with torch.no_grad():
        model.duration[-1].weight.zero_()
        model.duration[-1].bias.fill_(torch.log(torch.tensor(7.0)))  # every motion: 7 frames
    words, lengths = torch.randint(4, 12, (3, 5)), torch.tensor([5, 4, 3])
    r = beam_generate(
        model, words, lengths, MotionGenerationConfig(width=2, samples=3, max_length=20, seed=0, end="duration")
    )
    assert r.lengths.tolist() == [[8, 8]] * 3 and r.finished.all()  # ceil(7 / 2) = 4 steps of 2 frames
    ref = beam_generate(
        model,
        words,
        lengths,
        MotionGenerationConfig(width=2, samples=3, max_length=20, seed=0, end="duration"),
        search=sampling_beam_search_reference,
    )
    torch.testing.assert_close(r.scores, ref.scores, atol=1e-4, rtol=1e-5)
    capped = beam_generate(
        model, words, lengths, MotionGenerationConfig(width=2, samples=3, max_length=4, seed=0, end="duration")
    )
    assert capped.lengths.max() == 4  # never past max_length


def test_end_modes_are_checked_and_one_flag_per_hypothesis_is_seeded():
    model = _model()
    words, lengths = torch.randint(4, 12, (2, 5)), torch.tensor([5, 4])
    with pytest.raises(ValueError, match="generation.end must be one of"):
        beam_generate(model, words, lengths, MotionGenerationConfig(end="never"))
    with pytest.raises(ValueError, match="needs a model with a duration head"):
        beam_generate(model, words, lengths, MotionGenerationConfig(end="duration"))
    a = beam_generate(
        model,
        words,
        lengths,
        MotionGenerationConfig(width=3, samples=4, max_length=12, seed=2, end="flag_per_hypothesis"),
    )
    b = beam_generate(
        model,
        words,
        lengths,
        MotionGenerationConfig(width=3, samples=4, max_length=12, seed=2, end="flag_per_hypothesis"),
        search=sampling_beam_search_reference,
    )
    assert torch.equal(a.lengths, b.lengths)
    torch.testing.assert_close(a.scores, b.scores, atol=1e-4, rtol=1e-5)


def test_one_flag_draw_per_hypothesis_ends_later_than_one_per_candidate():
    """A flag off with probability 0.1 per step: ancestral sampling ends after about 10 steps; the
    beam returns the first W hypotheses to end, sooner; one draw per candidate sooner still."""
    model = _model()
    with torch.no_grad():
        head = model.decoder.head.linear
        head.weight[-1].zero_()
        head.bias[-1] = torch.logit(torch.tensor(0.9))
    words, lengths = torch.randint(4, 12, (64, 5)), torch.full((64,), 5)

    def mean_length(end: str, width: int, samples: int) -> float:
        r = beam_generate(
            model, words, lengths, MotionGenerationConfig(width=width, samples=samples, max_length=80, seed=0, end=end)
        )
        return float(r.lengths.float().mean())

    ancestral = mean_length("flag", 1, 1)
    assert 8 < ancestral < 12
    assert mean_length("flag", 5, 8) < 0.9 * mean_length("flag_per_hypothesis", 5, 8) < ancestral


def test_without_feedback_the_decoder_ignores_its_previous_step():
    model = _model(feed_previous=False, duration_head=True, progress_input=True)
    context = torch.randn(2, model.cfg.context_size)
    steps = torch.randn(2, 4, 45)
    a = model.decoder(steps, context, torch.tensor([4, 3]))
    b = model.decoder(torch.randn(2, 4, 45), context, torch.tensor([4, 3]))
    torch.testing.assert_close(a.means, b.means)
    c = model.decoder(steps, context, torch.tensor([4, 2]))  # the progress input still matters
    assert not torch.allclose(a.means[1], c.means[1])


def test_shared_noise_draws_one_normal_per_joint_for_the_frames_of_a_step():
    model = _model(reduction=3)
    with torch.no_grad():  # every component: mean 0 and the same scale for every frame and joint
        head = model.decoder.head.linear
        head.weight.zero_()
        head.bias.zero_()
        head.bias[-1] = 10.0  # the flag stays on
    words, lengths = torch.randint(4, 12, (2, 5)), torch.tensor([5, 4])
    shared = beam_generate(
        model, words, lengths, MotionGenerationConfig(width=2, samples=2, max_length=9, seed=0, shared_noise=True)
    )
    white = beam_generate(model, words, lengths, MotionGenerationConfig(width=2, samples=2, max_length=9, seed=0))
    steps = shared.frames[..., :9, :-1].reshape(2, 2, 3, 3, 44)  # [B, W, step, frame in step, J]
    assert torch.equal(steps[:, :, :, 0], steps[:, :, :, 1]) and torch.equal(steps[:, :, :, 0], steps[:, :, :, 2])
    white_steps = white.frames[..., :9, :-1].reshape(2, 2, 3, 3, 44)
    assert not torch.equal(white_steps[:, :, :, 0], white_steps[:, :, :, 1])
    assert float(shared.frames[..., :-1].std()) == pytest.approx(float(white.frames[..., :-1].std()), rel=0.3)
