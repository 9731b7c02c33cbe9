"""The motion tokenizer: shapes, padding independence, the EMA codebook and dead-code reset, and a
short training that reconstructs a motion."""

import pytest
import torch

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.masks import code_lengths
from m2l_l2m.models.quantizer import EMACodebook, perplexity
from m2l_l2m.models.tokenizer import (
    SPREAD_FLOOR,
    MotionTokenizer,
    TokenizerConfig,
    frame_spread,
    mean_frame,
    root_moves,
    with_active_flag,
)
from m2l_l2m.models.tokenizer_losses import reconstruction_loss, root_gate_loss


def _tokenizer(
    levels: int = 1, features: int = 6, seed: int = 0, posture: bool = True, spread: bool = False
) -> MotionTokenizer:
    torch.manual_seed(seed)
    cfg = TokenizerConfig(motion_features=features, codes=16, code_size=8, width=16, levels=levels, posture=posture,
                          spread=spread)  # fmt: skip
    return MotionTokenizer(cfg)


@pytest.mark.parametrize("levels", [1, 2])
def test_shapes_and_code_counts(levels: int):
    model = _tokenizer(levels).eval()
    frames, lengths = torch.randn(3, 13, 6), torch.tensor([13, 9, 1])
    rebuilt, quantized, _ = model(frames, lengths)
    assert rebuilt.shape == frames.shape
    stride = 2**levels
    assert code_lengths(lengths, stride).tolist() == [-(-n // stride) for n in (13, 9, 1)]
    tokens = model.encode(frames, lengths)
    codes, counts = tokens.codes, tokens.counts
    assert codes.shape == (3, -(-13 // stride)) and counts.tolist() == code_lengths(lengths, stride).tolist()
    assert torch.equal(codes, quantized.codes)
    assert (rebuilt[1, 9:] == 0).all() and (rebuilt[2, 1:] == 0).all()
    torch.testing.assert_close(tokens.posture[1], frames[1, :9].mean(0))
    decoded = model.decode(tokens)
    assert decoded.shape == (3, codes.shape[1] * stride, 6)
    assert (decoded[1, counts[1] * stride :] == 0).all()


def test_the_posture_is_added_back_and_required():
    model = _tokenizer().eval()
    frames = torch.randn(1, 8, 6) + 5.0
    tokens = model.encode(frames, torch.tensor([8]))
    shifted = model.decode(tokens._replace(posture=tokens.posture + 1.0))
    torch.testing.assert_close(shifted - model.decode(tokens), torch.ones(1, 8, 6))
    with pytest.raises(ValueError, match="posture"):
        model.decode(tokens._replace(posture=None))
    plain = _tokenizer(posture=False).eval()
    assert plain.encode(frames, torch.tensor([8])).posture is None


def test_frame_spread_is_each_feature_s_spread_over_real_frames_with_a_floor():
    frames = torch.tensor([[[1.0, 0.0], [3.0, 0.0], [9.0, 7.0]]])  # the third frame is padding
    lengths = torch.tensor([2])
    spread = frame_spread(frames, lengths, mean_frame(frames, lengths))
    torch.testing.assert_close(spread, torch.tensor([[(1.0 + SPREAD_FLOOR**2) ** 0.5, SPREAD_FLOOR]]))


def test_the_spread_scales_what_the_codes_say_and_is_required():
    model = _tokenizer(spread=True).eval()
    frames, lengths = torch.randn(2, 8, 6) * 3.0, torch.tensor([8, 5])
    tokens = model.encode(frames, lengths)
    torch.testing.assert_close(tokens.spread, frame_spread(frames, lengths, tokens.posture))
    about = model.decode(tokens) - tokens.posture[:, None]
    doubled = model.decode(tokens._replace(spread=tokens.spread * 2)) - tokens.posture[:, None]
    torch.testing.assert_close(doubled[0], 2 * about[0])
    torch.testing.assert_close(doubled[1, :6], 2 * about[1, :6])  # 3 codes of 2 frames: 6 frames of row 1
    assert (model.decode(tokens)[1, 6:] == 0).all()
    with pytest.raises(ValueError, match="spread"):
        model.decode(tokens._replace(spread=None))
    with pytest.raises(ConfigError, match="model.net.spread needs model.net.posture=true"):
        _tokenizer(posture=False, spread=True)
    assert _tokenizer().encode(frames, lengths).spread is None


def test_the_statistics_beside_the_codes_go_there_and_back():
    model = _tokenizer(spread=True).eval()
    tokens = model.encode(torch.randn(2, 8, 6), torch.tensor([8, 6]))
    statistics = model.statistics(tokens)
    assert model.statistics_width == 12 and statistics.shape == (2, 12)
    torch.testing.assert_close(statistics[:, 6:], tokens.spread.log())
    again = model.tokens_with(tokens.codes, tokens.counts, statistics)
    torch.testing.assert_close(again.posture, tokens.posture)
    torch.testing.assert_close(again.spread, tokens.spread)
    plain = _tokenizer()
    assert plain.statistics_width == 6 and _tokenizer(posture=False).statistics_width == 0
    assert plain.tokens_with(tokens.codes, tokens.counts, tokens.posture).spread is None


def test_a_motion_gets_the_same_codes_alone_and_in_a_padded_batch():
    model = _tokenizer(levels=2).eval()
    g = torch.Generator().manual_seed(1)
    short = torch.randn(1, 7, 6, generator=g)
    batch = torch.cat([short, torch.zeros(1, 12, 6)], dim=1)
    batch = torch.cat([batch, torch.randn(1, 19, 6, generator=g)])
    alone = model.encode(short, torch.tensor([7]))
    together = model.encode(batch, torch.tensor([7, 19]))
    assert alone.counts.item() == together.counts[0].item() == 2
    assert torch.equal(alone.codes[0], together.codes[0, :2])
    torch.testing.assert_close(model.decode(alone)[0], model.decode(together)[0, :8], atol=1e-5, rtol=0)


def test_ema_codebook_moves_codes_to_the_mean_of_their_outputs():
    book = EMACodebook(codes=2, size=2, decay=0.5, dead_after=100)
    book.train()
    outputs = torch.tensor([[[1.0, 0.0], [1.2, 0.0], [-1.0, 0.0], [-1.2, 0.0]]])
    book(outputs, torch.tensor([4]))  # the first batch seeds the codebook from its outputs
    book.embedding.copy_(torch.tensor([[1.0, 0.0], [-1.0, 0.0]]))
    book.embedding_sum.copy_(book.embedding)
    book.cluster_size.fill_(1.0)
    book(outputs, torch.tensor([4]))
    # counts: EMA 0.5 * 1 + 0.5 * 2 = 1.5; sums 0.5 * 1 + 0.5 * 2.2 = 1.6 -> 1.6 / 1.5 (Laplace smoothing ~1e-5)
    torch.testing.assert_close(book.embedding, torch.tensor([[1.6 / 1.5, 0.0], [-1.6 / 1.5, 0.0]]), atol=1e-4, rtol=0)
    quantized = book.eval()(outputs, torch.tensor([4]))
    assert quantized.codes.tolist() == [[0, 0, 1, 1]]


def test_dead_codes_are_reset_to_encoder_outputs():
    torch.manual_seed(0)
    book = EMACodebook(codes=4, size=2, decay=0.9, dead_after=2).train()
    outputs = torch.tensor([[[5.0, 5.0], [5.1, 5.0]]])
    book(outputs, torch.tensor([2]))
    book.embedding.copy_(torch.tensor([[5.0, 5.0], [50.0, 50.0], [60.0, 60.0], [70.0, 70.0]]))
    book.embedding_sum.copy_(book.embedding)
    book.unused.zero_()
    book(outputs, torch.tensor([2]))
    assert book.unused.tolist() == [0, 1, 1, 1]
    book(outputs, torch.tensor([2]))  # codes 1-3 unused for 2 steps: reset near the outputs
    assert book.unused.tolist() == [0, 0, 0, 0]
    assert (book.embedding - torch.tensor([5.05, 5.0])).abs().max() < 0.2


def test_padding_never_enters_the_codebook_update():
    book = EMACodebook(codes=2, size=1, decay=0.5, dead_after=100).train()
    book(torch.tensor([[[1.0], [3.0]]]), torch.tensor([2]))
    book.embedding.copy_(torch.tensor([[1.0], [3.0]]))
    book.embedding_sum.copy_(book.embedding)
    book.cluster_size.fill_(1.0)
    book(torch.tensor([[[1.0], [1000.0]]]), torch.tensor([1]))  # the second step is padding
    torch.testing.assert_close(book.embedding, torch.tensor([[1.0], [3.0]]), atol=1e-4, rtol=0)


def test_reconstruction_loss_masks_padding_and_counts_differences():
    frames = torch.zeros(1, 4, 2)
    rebuilt = torch.zeros(1, 4, 2)
    rebuilt[0, 3] = 100.0  # padding: not counted
    frame_loss, velocity_loss = reconstruction_loss(rebuilt, frames, torch.tensor([3]), 0.5)
    assert frame_loss.item() == 0.0 and velocity_loss.item() == 0.0
    rebuilt[0, 1] = 0.5  # smooth L1 of 0.5 is 0.125; 1 of 6 values
    frame_loss, velocity_loss = reconstruction_loss(rebuilt, frames, torch.tensor([3]), 0.5)
    assert frame_loss.item() == pytest.approx(0.125 * 2 / 6)
    assert velocity_loss.item() == pytest.approx(0.125 * 4 / 4)
    rebuilt[0, 1] = torch.tensor([0.0, 0.5])  # only the second feature (a root column) is off
    _, velocity_loss = reconstruction_loss(rebuilt, frames, torch.tensor([3]), 0.5)
    assert velocity_loss.item() == pytest.approx(0.125 * 2 / 4)


def test_perplexity_and_usage():
    codes = torch.tensor([[0, 1, 2, 3, 9, 9]])
    value, used = perplexity(codes, torch.tensor([4]), 16)
    assert used == 4 and value == pytest.approx(4.0)
    assert perplexity(torch.tensor([[5, 5, 5]]), torch.tensor([3]), 16) == (pytest.approx(1.0), 1)


def test_with_active_flag():
    flagged = with_active_flag(torch.ones(2, 3, 1), torch.tensor([3, 1]))
    assert flagged[..., -1].tolist() == [[1, 1, 1], [1, 0, 0]]


def test_bad_sizes_are_refused_naming_the_key():
    with pytest.raises(ValueError, match="model.net.codes"):
        TokenizerConfig(motion_features=4, codes=0)
    with pytest.raises(ValueError, match="model.net.decay"):
        TokenizerConfig(motion_features=4, decay=1.0)


def test_a_few_steps_of_training_reconstruct_a_motion():
    torch.manual_seed(0)
    t = torch.arange(24, dtype=torch.float32) / 10
    motion = torch.stack([torch.sin(2 * torch.pi * t * f) for f in (0.5, 1.0, 0.8, 0.3)], dim=1)[None]
    lengths = torch.tensor([24])
    model = MotionTokenizer(TokenizerConfig(motion_features=4, codes=32, code_size=8, width=32, dead_after=5))
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        rebuilt, quantized, _ = model(motion, lengths)
        frame_loss, velocity_loss = reconstruction_loss(rebuilt, motion, lengths, 0.5)
        loss = frame_loss + 0.5 * velocity_loss + 0.02 * quantized.commitment
        first = first if first is not None else loss.item()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    model.eval()
    rebuilt = model.decode(model.encode(motion, lengths))[:, :24]
    rmse = (rebuilt - motion).pow(2).mean().sqrt().item()
    assert rmse < 0.15, rmse  # the motion's own std is about 0.7


def test_the_tokenizer_module_loads_retired_options_at_their_neutral_value_only(tiny_release):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.errors import ConfigError
    from m2l_l2m.lit.tokenizer_module import TokenizerModule

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, root_features=True)
    dm.setup()
    old = {"velocity_on": "all", "loss_beta": 1.0, "root_weight": 1.0, "root_beta": None}  # an older checkpoint's
    module = TokenizerModule(dm.checkpoint_state(), net={"root_gate_input": "decoder"}, **old)
    assert not hasattr(module, "feature_weights") and "root_gate_input" not in module.model.cfg.to_dict()
    for key, value in {"loss_beta": 0.1, "root_weight": 3.0, "root_beta": 0.05, "velocity_on": "joints"}.items():
        with pytest.raises(ConfigError, match=f"model.{key}={value!r} is retired .* the last commit that has it is"):
            TokenizerModule(dm.checkpoint_state(), **{key: value})
    with pytest.raises(ConfigError, match="model.net.root_gate_input='codes' is retired"):
        TokenizerModule(dm.checkpoint_state(), net={"root_gate_input": "codes"})
    with pytest.raises(TypeError, match="unknown tokenizer option"):
        TokenizerModule(dm.checkpoint_state(), loss_weight=1.0)


def test_root_moves_tells_a_still_root_from_a_moving_one_over_real_frames():
    frames = torch.randn(3, 6, 5)
    frames[0, :, 3:] = torch.tensor([0.7, -1.2])  # a still root block (constant features)
    frames[2, :4, 3:] = 2.0  # still over its 4 real frames; its padding differs
    lengths = torch.tensor([6, 6, 4])
    assert root_moves(frames, lengths, 2).tolist() == [False, True, False]
    target = torch.tensor([0.0, 1.0, 0.0])
    logits = torch.tensor([-3.0, 2.0, 0.5])
    expected = torch.nn.functional.binary_cross_entropy_with_logits(logits, target)
    torch.testing.assert_close(root_gate_loss(logits, frames, lengths, 2), expected)


def test_the_root_gate_holds_a_still_root_at_its_mean_and_leaves_the_joints_alone():
    torch.manual_seed(0)
    cfg = TokenizerConfig(motion_features=6, codes=16, code_size=8, width=16, root_columns=2, root_gate=True)
    model = MotionTokenizer(cfg)
    frames, lengths = torch.randn(2, 8, 6), torch.tensor([8, 6])
    out = model(frames, lengths)  # training: the root ungated, the gate's logits beside
    assert out.frames.shape == frames.shape and out.root_moving.shape == (2,)
    model.eval()
    with torch.no_grad():
        model.decoder.out[1].bias[-1] = -1e3  # every motion's root still
    tokens = model.encode(frames, lengths)
    still = model.decode(tokens)
    for row, n in enumerate((8, 6)):
        torch.testing.assert_close(still[row, :n, 4:], tokens.posture[row, 4:].expand(n, 2))
    with torch.no_grad():
        model.decoder.out[1].bias[-1] = 1e3  # every root moving: the root block as the decoder wrote it
    moving = model.decode(tokens)
    torch.testing.assert_close(moving[..., :4], still[..., :4])
    assert not torch.allclose(moving[0, :, 4:], still[0, :, 4:])
    eval_out = model(frames, lengths)  # out of training forward gates as decode does
    assert eval_out.root_moving.gt(0).all()


def test_the_root_gate_needs_a_root_block_and_a_posture():
    with pytest.raises(ValueError, match="model.net.root_gate needs the root block"):
        TokenizerConfig(motion_features=6, root_gate=True)
    with pytest.raises(ValueError, match="model.net.root_gate needs"):
        TokenizerConfig(motion_features=6, root_columns=2, root_gate=True, posture=False)
    with pytest.raises(ValueError, match="model.net.root_columns must be in"):
        TokenizerConfig(motion_features=6, root_columns=7)


@pytest.mark.slow
def test_the_tokenizer_module_trains_the_root_gate_on_the_root_block(tiny_release):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.errors import ConfigError
    from m2l_l2m.lit.tokenizer_module import TokenizerModule

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, root_features=True,
                                  batch_size=4)  # fmt: skip
    dm.setup()
    net = {"codes": 16, "code_size": 8, "width": 16, "root_gate": True}
    module = TokenizerModule(dm.checkpoint_state(), net=net, root_gate_weight=0.5)
    assert module.model.cfg.root_columns == 4 and module.model.cfg.root_gate
    batch = next(iter(dm.train_dataloader()))
    module.train()
    module._losses(batch)  # the codebook starts from the data in its first training step
    module.eval()  # no codebook update: the two calls below see the same codebook
    frame_loss, velocity_loss, commitment, gate_loss, _ = module._losses(batch)
    assert gate_loss.item() > 0  # an untrained gate's cross entropy
    expected = frame_loss + 0.5 * velocity_loss + 0.02 * commitment + 0.5 * gate_loss
    torch.testing.assert_close(module.training_step(batch, 0), expected)
    with pytest.raises(ConfigError, match="model.root_gate_weight must be >= 0"):
        TokenizerModule(dm.checkpoint_state(), net=net, root_gate_weight=-1.0)
    dm_plain = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None)
    dm_plain.setup()
    with pytest.raises(ConfigError, match="root_gate needs the root block"):
        TokenizerModule(dm_plain.checkpoint_state(), net=net)


def test_amplified_statistics_multiply_the_whole_spread_and_keep_the_posture():
    from m2l_l2m.models.tokenizer import MotionTokenizer, TokenizerConfig

    spread = MotionTokenizer(TokenizerConfig(motion_features=3, codes=4, code_size=2, width=4, spread=True))
    statistics = torch.tensor([[0.1, 0.2, 0.3, 0.0, -1.0, 0.5], [1.0, 1.0, 1.0, 0.2, 0.2, 0.2]])
    out = spread.amplified(statistics, torch.tensor([0.5, -0.25]))
    torch.testing.assert_close(out[:, :3], statistics[:, :3])
    torch.testing.assert_close(out[:, 3:], statistics[:, 3:] + torch.tensor([[0.5], [-0.25]]))
    tokens = spread.tokens_with(torch.zeros(2, 1, dtype=torch.long), torch.ones(2, dtype=torch.long), out)
    torch.testing.assert_close(tokens.spread[0], statistics[0, 3:].exp() * torch.tensor(0.5).exp())
    plain = MotionTokenizer(TokenizerConfig(motion_features=3, codes=4, code_size=2, width=4))
    torch.testing.assert_close(plain.amplified(statistics[:, :3], torch.tensor([0.5, 0.5])), statistics[:, :3])
