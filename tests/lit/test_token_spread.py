"""The token model over a tokenizer with ``model.net.spread``: its posture head writes the posture and
the log spread, is trained on both, and its motions are decoded with the spread it predicts."""

import torch


def _module(tiny_release):
    from m2l_l2m.data.datamodule import MotionLanguageDataModule
    from m2l_l2m.lit.l2m_tokens_module import L2MTokensModule

    dm = MotionLanguageDataModule(source="kitml", path=str(tiny_release), cache_dir=None, batch_size=4)
    dm.setup()
    features = len(dm.checkpoint_state()["joints"])
    tokenizer = {"motion_features": features, "codes": 8, "code_size": 4, "width": 8, "spread": True}
    torch.manual_seed(0)
    module = L2MTokensModule(dm.checkpoint_state(), tokenizer_net=tokenizer, net={"decoder_units": 16},
                             generation={"max_length": 6})  # fmt: skip
    return module, dm, features


def _two_sentences(tiny_release):
    """The module in eval mode, F, and the words [2, L] and lengths [2] of two training sentences."""
    module, dm, features = _module(tiny_release)
    module.eval()
    batch = next(iter(dm.train_dataloader()))
    return module, features, batch.words[:2], batch.word_lengths[:2]


def test_the_posture_head_writes_the_posture_and_the_log_spread(tiny_release):
    module, dm, features = _module(tiny_release)
    assert module.model.cfg.posture_features == 2 * features
    batch = next(iter(dm.train_dataloader()))
    target = module.tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths)
    statistics = module.tokenizer.statistics(target)
    torch.testing.assert_close(statistics[:, features:], target.spread.log())
    _, head_loss, _ = module._losses(batch)
    context = module.model.initial_state(batch.words, batch.word_lengths)[1]
    posture = module.model.predict(context)[0]
    # the heads' loss holds the posture head's squared error over both halves (and the count's)
    assert head_loss.item() >= ((posture - statistics) ** 2).mean().item() - 1e-6


def test_generated_motions_are_decoded_with_the_predicted_spread(tiny_release):
    module, features, words, lengths = _two_sentences(tiny_release)
    result = module.generate(words, lengths, width=1, strategy="beam")
    from m2l_l2m.decoding.token_generate import search_tokens
    from m2l_l2m.lit.l2m_tokens_module import tokens_to_codes

    cfg = module.generation_config.replace(width=1, strategy="beam")
    searched, statistics = search_tokens(module.model, words, lengths, cfg)
    codes, counts = tokens_to_codes(searched.tokens[:, 0], searched.lengths[:, 0], searched.finished[:, 0])
    tokens = module.tokenizer.tokens_with(codes, counts, statistics)
    torch.testing.assert_close(tokens.spread, statistics[:, features:].exp())
    expected = module.tokenizer.decode(tokens)
    torch.testing.assert_close(result.frames[:, 0, : expected.shape[1], :-1], expected)


def test_a_drawn_amplitude_scales_each_motions_whole_spread(tiny_release):
    from m2l_l2m.decoding.token_generate import amplitude_draws, search_tokens

    module, features, words, lengths = _two_sentences(tiny_release)
    plain = module.generate(words, lengths, width=3, strategy="beam")
    drawn = module.generate(words, lengths, width=3, strategy="beam", spread_draw=0.5)
    assert torch.equal(drawn.lengths, plain.lengths)  # the same codes: only the amplitude moves
    factors = amplitude_draws(2, 3, 0.5, module.generation_config.seed).exp().reshape(2, 3)
    assert factors[:, 0].tolist() == [1.0, 1.0] and len({round(float(f), 4) for f in factors[:, 1:].flatten()}) == 4
    assert torch.equal(drawn.frames[:, 0], plain.frames[:, 0])  # the best motion of each sentence as it was
    _, statistics = search_tokens(module.model, words, lengths, module.generation_config.replace(width=3))
    posture = statistics[:, :features]
    for i in range(2):
        for r in range(3):
            n = int(plain.lengths[i, r])
            about = plain.frames[i, r, :n, :-1] - posture[i]
            torch.testing.assert_close(drawn.frames[i, r, :n, :-1] - posture[i], about * factors[i, r],
                                       atol=1e-5, rtol=1e-4)  # fmt: skip


def test_the_spread_residual_diagnostic_reads_the_heads_miss(tiny_release, monkeypatch):
    import numpy as np

    import m2l_l2m.research.runs as runs
    from m2l_l2m.research.spread_residual import spread_residuals

    module, dm, features = _module(tiny_release)
    module.eval()
    monkeypatch.setattr(runs, "load_generator", lambda run: (module, dm))
    out = spread_residuals("unused", ("train",))["train"]
    shared = []
    for batch in dm.eval_dataloader("train", "annotations", shard=False):
        with torch.no_grad():
            truth = module.tokenizer.encode(batch.motion[..., :-1], batch.motion_lengths).spread.log()
            context = module.model.initial_state(batch.words, batch.word_lengths)[1]
            shared += (module.model.predict(context)[0][:, features:] - truth).mean(-1).tolist()
    assert out["annotations"] == len(shared)
    assert out["amplitude_miss"] == {"mean": round(float(np.mean(shared)), 4), "std": round(float(np.std(shared)), 4)}
    assert out["feature_miss_std"] > 0 and out["recorded_amplitude_std"] >= 0
