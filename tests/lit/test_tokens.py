"""The tokenizer and the token model end to end on the tiny corpus, through m2l-train and m2l-eval
as a user runs them: training, the checkpoint that generates alone, evaluation, and clear errors."""

import json

import pytest
import torch
from helpers import run_tool as _run

from m2l_l2m.lit.loading import load_module


def test_the_tokenizer_trains_and_reports_its_codebook(tokenizer_run):
    metrics = json.loads((tokenizer_run / "metrics.json").read_text())
    assert metrics["task"] == "tokenizer"
    assert metrics["metrics"]["val/loss"] < 1.0
    assert 1 <= metrics["metrics"]["val/codes_used"] <= 32
    assert metrics["metrics"]["val/perplexity"] >= 1.0
    module = load_module(tokenizer_run / "checkpoints" / "last.ckpt", "tokenizer")
    assert module.model.cfg.codes == 32 and module.model.cfg.posture


def test_the_tokenizer_evaluation_writes_reconstruction_and_codebook_tables(smoke_run, tokenizer_run, tmp_path):
    out = tmp_path / "eval"
    result = _run("m2l-eval", f"ckpt_path={tokenizer_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}",
                  "splits=[test]", f"hydra.run.dir={out}")  # fmt: skip
    results = json.loads((out / "results.json").read_text())
    r = results["reconstruction"]["test"]
    assert r["rmse_z"] > 0 and r["position_error_mm"] > 0 and r["root_path_error_mm"] is None  # no root block
    assert set(r["rmse_degrees"]) == {"torso and head", "left arm", "right arm", "left leg", "right leg"}
    assert results["codebook"]["test"]["used"] >= 1
    bleu = results["describer_bleu"]["test"]
    assert len(bleu["recorded"]) == len(bleu["rebuilt"]) == 5
    ratio = bleu["ratio"]  # rank 1 rebuilt / recorded, with its paired bootstrap interval (None: recorded BLEU 0)
    if bleu["recorded"][0] == 0:
        assert ratio is None
    else:
        assert ratio["value"] == pytest.approx(bleu["rebuilt"][0] / bleu["recorded"][0], rel=1e-6)
        assert ratio["low"] <= ratio["value"] <= ratio["high"] and ratio["level"] == 0.95
        assert "interval of the ratio" in result.stdout
    semantics = results["describer_semantics"]["test"]  # the synthetic corpus: what each keeps
    assert set(semantics) == {"recorded", "rebuilt"} and semantics["recorded"]["n"] == semantics["rebuilt"]["n"] > 0
    assert 0.0 <= semantics["rebuilt"]["kind"] <= 1.0
    assert "Motion tokenizer: reconstruction" in result.stdout and "recorded against reconstructed" in result.stdout
    velocity = results["velocity_by_kind"]["test"]  # the synthetic corpus: the reconstructions' speed per kind
    assert velocity["ratio"] and all(r > 0 for r in velocity["ratio"].values())
    assert 0.0 <= velocity["within_25pct"] <= 1.0 and "Mean |velocity| of the reconstructions" in result.stdout
    judged = results["judge_by_kind"]["test"]  # the independent judge's ceiling with these codes
    assert set(judged["per_kind"]) == set(velocity["ratio"]) and 0.0 <= judged["rebuilt"] <= 1.0
    assert "The independent judge on the reconstructions" in result.stdout
    codes = [json.loads(line) for line in (out / "codes.jsonl").read_text().splitlines()]
    assert codes and all(line["split"] == "test" for line in codes)


@pytest.mark.slow
def test_a_tokenizer_evaluates_on_a_fresh_sample_of_the_generator(smoke_run, tokenizer_run, tmp_path):
    from m2l_l2m.evaluation.common import datamodule_for

    out = tmp_path / "eval"
    result = _run("m2l-eval", f"ckpt_path={tokenizer_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}", "data.seed=1",
                  "splits=[train,val,test]", f"hydra.run.dir={out}")  # fmt: skip
    results = json.loads((out / "results.json").read_text())
    assert results["corpus"] == "synthetic tiny seed 1" and "Corpus: synthetic tiny seed 1." in result.stdout
    assert set(results["reconstruction"]) == set(results["describer_bleu"]) == {"train", "val", "test"}
    assert all(0 < r["position_error_mm"] < 1000 for r in results["reconstruction"].values())
    codes = [json.loads(line) for line in (out / "codes.jsonl").read_text().splitlines()]
    config = load_module(tokenizer_run / "checkpoints" / "last.ckpt", "tokenizer").hparams.data_state["data_config"]
    for seed in (0, 1):  # every motion of the seed-1 corpus once (the two ID lists overlap, they differ)
        dm = datamodule_for(config, {"seed": seed}, 8)
        ids = sorted(dm.corpus.motion_ids[i] for s in ("train", "val", "test") for i in dm.corpus.splits[s])
        assert (sorted(line["id"] for line in codes) == ids) == (seed == 1)
    # the other checkpoints read their own corpus's z-scores and words: refused, saying why
    refused = _run("m2l-eval", f"ckpt_path={smoke_run['run']}", "data.seed=1", f"hydra.run.dir={tmp_path / 'm2l'}",
                   check=False)  # fmt: skip
    assert refused.returncode != 0 and "data.seed: another synthetic corpus is for a tokenizer" in refused.stderr


def test_the_token_model_trains_with_the_round_trip_and_generates_from_its_checkpoint_alone(tokens_run, tmp_path):
    metrics = json.loads((tokens_run / "metrics.json").read_text())
    assert metrics["task"] == "l2m_tokens"
    assert "val/rt_bleu_rank1" in metrics["metrics"] and "val/head_loss" in metrics["metrics"]
    assert list((tokens_run / "plots").glob("filmstrip_*.png"))  # the generated-motion pictures
    module = load_module(tokens_run / "checkpoints" / "last.ckpt", "l2m")  # its tokenizer travels inside
    words = torch.tensor([module.vocab.encode(["a", "person", "walks", "forward"])])
    result = module.generate(words, torch.tensor([words.shape[1]]))
    assert result.frames.shape[:2] == (1, 5) and result.frames.shape[-1] == 45
    assert (result.lengths % 2 == 0).all() and (result.scores[:, :-1] >= result.scores[:, 1:]).all()
    for k in range(5):
        n = int(result.lengths[0, k])
        assert (result.frames[0, k, :n, -1] == 1).all() and (result.frames[0, k, n:] == 0).all()
    again = module.generate(words, torch.tensor([words.shape[1]]))
    assert torch.equal(result.frames, again.frames)  # seeded
    agreed = module.generate(words, torch.tensor([words.shape[1]]), rank="consensus")  # the same five, reordered
    assert sorted(agreed.scores[0].tolist()) == sorted(result.scores[0].tolist())
    first = result.scores[0].tolist().index(agreed.scores[0, 0].item())
    assert torch.equal(agreed.frames[0, 0], result.frames[0, first])
    # eight drawn, the five nearest the others kept: the first five of the eight ordered by consensus
    chosen = module.generate(words, torch.tensor([words.shape[1]]), rank="consensus", candidates=8)
    eight = module.generate(words, torch.tensor([words.shape[1]]), rank="consensus", width=8)
    assert chosen.frames.shape[1] == 5 and torch.equal(chosen.scores, eight.scores[:, :5])
    assert torch.equal(chosen.frames[:, :, : eight.frames.shape[2]], eight.frames[:, :5, : chosen.frames.shape[2]])


def test_a_sentence_of_several_steps_is_written_a_clause_at_a_time(tokens_run):
    module = load_module(tokens_run / "checkpoints" / "last.ckpt", "l2m")
    assert module.clause_openers == frozenset(module.hparams.data_state["clause_openers"])
    sentences = [["a", "person", "walks", "forward"], ["a", "person", "walks", "forward", "and", "then", "waves"]]
    encoded = [module.vocab.encode(s) for s in sentences]
    words = torch.zeros(2, max(map(len, encoded)), dtype=torch.long)
    for i, ids in enumerate(encoded):
        words[i, : len(ids)] = torch.tensor(ids)
    lengths = torch.tensor([len(ids) for ids in encoded])
    whole = module.generate(words, lengths, steps="sentence")
    stepwise = module.generate(words, lengths, steps="clauses", step_blend=2, step_rests="keep")
    one = whole.lengths[0, 0]
    assert torch.equal(stepwise.frames[0, :, :one], whole.frames[0, :, :one])  # one action: unchanged
    clauses = [module.vocab.encode(["a", "person", "walks", "forward"]), module.vocab.encode(["a", "person", "waves"])]
    both = torch.zeros(2, 6, dtype=torch.long)
    for i, ids in enumerate(clauses):
        both[i, : len(ids)] = torch.tensor(ids)
    alone = module.generate(both, torch.tensor([6, 5]))  # the two clauses, searched as the module searches them
    assert stepwise.lengths[1].tolist() == (alone.lengths[0] + alone.lengths[1] - 2).tolist()
    assert torch.allclose(stepwise.scores[1], alone.scores.sum(0))
    n = int(alone.lengths[0, 0])
    assert torch.equal(stepwise.frames[1, 0, : n - 2], alone.frames[0, 0, : n - 2])
    second = int(alone.lengths[1, 0])
    assert torch.equal(stepwise.frames[1, 0, n : n - 2 + second], alone.frames[1, 0, 2:second])
    assert stepwise.joins[0] == [[]] * 5 and stepwise.joins[1][0] == [n - 1]  # the blend's middle
    assert module._rest_shares(both, torch.tensor([6, 5])) is None  # no rest head (net.span_input): nothing cut
    from m2l_l2m.research.step_generation import clause_pieces

    (pieces,) = clause_pieces(module, ["A person walks forward, and then waves."])  # each clause alone
    assert [p.shape[0] for p in pieces] == alone.lengths[:, 0].tolist()
    assert all(torch.equal(torch.from_numpy(p), alone.frames[c, 0, : p.shape[0], :-1]) for c, p in enumerate(pieces))
    assert torch.equal(module.generate(words, lengths, steps="clauses", step_blend=2).frames, stepwise.frames)


@pytest.mark.slow
def test_m2l_generate_names_the_steps_it_writes_a_motion_each_for(tokens_run, tmp_path):
    sentence = "A person walks forward and then waves."
    two = _run("m2l", "generate", str(tokens_run), sentence, "--out", str(tmp_path / "a"))
    assert "2 steps, a motion each, joined: a person walks forward | a person waves" in two.stdout
    one = _run("m2l", "generate", str(tokens_run), "A person walks forward.", "--out", str(tmp_path / "b"))
    assert "steps, a motion each" not in one.stdout and len(list((tmp_path / "b").glob("rank*_mmm.xml"))) == 5


def test_the_progress_count_span_and_pace_inputs_train_and_generate_from_the_checkpoint(tokenizer_run, tmp_path):
    run = tmp_path / "counted"
    _run("m2l-train", "experiment=smoke", "task=l2m_tokens", f"model.tokenizer_ckpt={tokenizer_run}",
         "model.net.progress_input=true", "model.net.count_input=true", "model.net.span_input=true",
         "model.net.pace_input=true", "trainer.max_epochs=1",
         "callbacks.tsne=null", "callbacks.generated_motions=null", f"hydra.run.dir={run}")  # fmt: skip
    module = load_module(run / "checkpoints" / "last.ckpt", "l2m")
    assert module.model.cfg.count_input and module.model.decoder.cfg.step_extras == 5
    assert module.model.decoder.cfg.span_input and module.model.rests is not None
    assert module.model.cfg.pace_input and module.model.pace is not None
    assert "val/head_loss" in json.loads((run / "metrics.json").read_text())["metrics"]
    words = torch.tensor([module.vocab.encode(["a", "person", "waves", "three", "times"]),
                          module.vocab.encode(["a", "person", "waves", "twice", "slowly"])])  # fmt: skip
    assert module.model.named_counts(words).tolist() == [3.0, 2.0]  # rebuilt from the checkpoint's vocabulary
    result = module.generate(words[:1], torch.tensor([words.shape[1]]))
    assert result.frames.shape[:2] == (1, 5) and (result.lengths > 0).all()
    # the pace check reads the head's period in seconds: log period in codes, codes of `stride` frames at 10 Hz
    from types import SimpleNamespace

    from m2l_l2m.research.pace_check import head_periods

    lengths = torch.tensor([5, 5])
    pace = module.model.predict(module.model.initial_state(words, lengths)[1])[3].detach()
    stride = module.tokenizer.cfg.stride
    expected = [float(p[1].exp()) * stride / 10 if p[0] > 0 else 0.0 for p in pace]
    assert head_periods(module, SimpleNamespace(words=words, word_lengths=lengths)) == pytest.approx(expected)


def test_the_token_model_evaluates_like_the_mixture_model(smoke_run, tokens_run, tmp_path):
    out = tmp_path / "eval"
    _run("m2l-eval", f"ckpt_path={tokens_run}", f"roundtrip.m2l_ckpt={smoke_run['run']}", "splits=[test]",
         "generation.strategy=beam", f"hydra.run.dir={out}")  # fmt: skip
    results = json.loads((out / "results.json").read_text())
    assert results["task"] == "l2m" and results["model"] == "l2m_tokens"
    assert len(results["roundtrip_bleu"]["test"]) == 5
    assert "kind_fidelity" in results


def test_token_model_errors_are_clear(smoke_run, tokenizer_run, tmp_path):
    bad_key = _run("m2l-train", "experiment=smoke", "task=l2m_tokens", f"model.tokenizer_ckpt={tokenizer_run}",
                   "+model.generation.topk=3", f"hydra.run.dir={tmp_path / 'a'}", check=False)  # fmt: skip
    assert bad_key.returncode != 0 and "topk" in bad_key.stderr
    not_a_tokenizer = _run("m2l-train", "experiment=smoke", "task=l2m_tokens",
                           f"model.tokenizer_ckpt={smoke_run['run']}", f"hydra.run.dir={tmp_path / 'b'}",
                           check=False)  # fmt: skip
    assert not_a_tokenizer.returncode != 0 and "tokenizer" in not_a_tokenizer.stderr
    other_data = _run("m2l-train", "experiment=smoke", "task=l2m_tokens", f"model.tokenizer_ckpt={tokenizer_run}",
                      "data.root_features=true", f"hydra.run.dir={tmp_path / 'c'}", check=False)  # fmt: skip
    assert other_data.returncode != 0 and "root_features" in other_data.stderr
    retired = _run("m2l-train", "experiment=smoke", "task=tokenizer", "+model.velocity_on=joints",
                   f"hydra.run.dir={tmp_path / 'd'}", check=False)  # fmt: skip
    assert retired.returncode != 0 and "model.velocity_on='joints' is retired" in retired.stderr


def test_the_token_oracles_split_what_the_posture_the_codes_and_the_length_lose(smoke_run, tokens_run):
    from m2l_l2m.research.token_oracles import token_oracles

    result = token_oracles(str(tokens_run), str(smoke_run["run"]), "test")
    assert set(result) == {"generated", "recorded_posture", "recorded_codes", "recorded_length", "recorded"}
    sizes = {name: a["n"] for name, a in result.items()}
    assert len(set(sizes.values())) == 1 and sizes["generated"] > 0  # one description per sentence each
    assert all(0.0 <= a["kind"] <= 1.0 for a in result.values())
    assert len({a["repeats_named"] for a in result.values()}) == 1  # the same sentences for every variant
    assert all(a["repeats"] is None or 0.0 <= a["repeats"] <= 1.0 for a in result.values())
    for a in result.values():
        assert sum(sum(row.values()) for row in a["repeats_confusion"].values()) == a["repeats_named"]
        assert a["velocity_ratio"] and 0.0 <= a["velocity_within_25pct"] <= 1.0


def test_count_samples_reads_every_sample_at_the_recordings_length(tokens_run):
    from m2l_l2m.research.count_samples import count_samples

    result = count_samples(str(tokens_run), "test", "beam")
    assert result["strategy"] == "beam" and result["n"] == len(result["sentences"])
    width = load_module(tokens_run / "checkpoints" / "last.ckpt", "l2m").generation_config.width
    for s in result["sentences"]:
        assert len(s["samples"]) == width and s["named"] >= 1 and isinstance(s["recorded"], int)
    assert result["n"] > 0 and 0.0 <= result["rank1"] <= result["any"] <= 1.0


def test_counter_check_reads_the_recordings_of_each_split(tokens_run):
    from m2l_l2m.research.counter_check import counter_check, main

    result = counter_check(str(tokens_run), ("train", "test"))
    assert set(result) == {"rules", "train", "test"} and result["rules"]
    for split in ("train", "test"):
        r = result[split]
        assert r["n"] == sum(n for n, _ in r["kinds"].values()) > 0
        weighted = sum(n * share for n, share in r["kinds"].values()) / r["n"]
        assert abs(weighted - r["right"]) < 1e-2 and 0.0 <= r["right"] <= 1.0
    assert set(next(iter(result["rules"].values()))) == {"joint", "per", "smooth", "hysteresis", "start_below"}
    assert main([]) == 2


def test_pace_check_and_the_counter_fit_benchmark_read_a_token_run(tokens_run):
    from m2l_l2m.research.counter_fit import counter_fit
    from m2l_l2m.research.pace_check import main, pace_check

    result = pace_check(str(tokens_run), "test")
    rows, overall = result["rows"], result["all_kinds"]
    assert rows and {r["kind"] for r in overall} == {"all"}
    assert sum(r["n"] for r in rows) == sum(r["n"] for r in overall) > 0  # every test sentence once
    assert all(0.0 <= r["generated_cyclic"] <= 1.0 and (r["ratio"] is None or r["ratio"] > 0) for r in rows)
    assert not any("head_s" in r for r in rows)  # no pace head, no head columns
    beam = pace_check(str(tokens_run), "test", pace_scale=2.0, generation={"strategy": "beam"})
    assert beam["generation"] == {"strategy": "beam"} and beam["pace_scale"] == 2.0
    assert sum(r["n"] for r in beam["rows"]) == sum(r["n"] for r in rows)
    assert main([]) == 2
    fit = counter_fit(str(tokens_run), repeats=1)
    assert fit["seconds"] > 0 and fit["motions"] > 0 and fit["kinds"] >= 1 and 0.0 <= fit["fit_accuracy"] <= 1.0


def test_bench_speed_times_each_trained_generator(l2m_run, tokens_run):
    result = _run("m2l", "bench", "speed", str(l2m_run), str(tokens_run), "--sentences", "4", "--repeats", "1",
                  "--json")  # fmt: skip
    rows = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    assert [r["model"] for r in rows] == ["l2m", "l2m_tokens"]
    assert all(r["sentences"] == 4 and r["seconds"] > 0 and r["motions_per_s"] == 4 * r["width"] / r["seconds"]
               for r in rows)  # fmt: skip


def _with_old_options(checkpoint_path, tmp_path, name, edit):
    """A copy of a checkpoint whose hyperparameters ``edit`` changes in place (as an older commit wrote them)."""
    checkpoint = torch.load(checkpoint_path, map_location="cpu", weights_only=True)
    edit(checkpoint["hyper_parameters"])
    path = tmp_path / name
    torch.save(checkpoint, path)
    return path


def test_checkpoints_written_with_the_retired_options_still_load_and_generate_alike(tokenizer_run, tokens_run,
                                                                                   tmp_path):  # fmt: skip
    from m2l_l2m.errors import ConfigError

    def old_tokenizer(h):
        h.update(velocity_on="all", loss_beta=1.0, root_weight=1.0, root_beta=None)
        h["net"] = {**(h.get("net") or {}), "root_gate_input": "decoder"}

    def old_token_model(h):
        h["net"] = {**(h.get("net") or {}), "heads_encoder": False, "pace_detached": False, "guidance_dropout": 0.0}
        h["generation"] = {**h["generation"], "repeat_grace": 0, "guidance": 0.0}
        h["tokenizer_net"] = {**h["tokenizer_net"], "root_gate_input": "decoder"}

    old = load_module(_with_old_options(tokenizer_run / "checkpoints" / "last.ckpt", tmp_path, "t.ckpt",
                                        old_tokenizer), "tokenizer")  # fmt: skip
    assert old.model.cfg == load_module(tokenizer_run / "checkpoints" / "last.ckpt", "tokenizer").model.cfg
    new = load_module(tokens_run / "checkpoints" / "last.ckpt", "l2m")
    old = load_module(_with_old_options(tokens_run / "checkpoints" / "last.ckpt", tmp_path, "m.ckpt",
                                        old_token_model), "l2m")  # fmt: skip
    assert old.generation_config == new.generation_config and old.model.cfg == new.model.cfg
    words, lengths = torch.tensor([[4, 5, 6]]), torch.tensor([3])
    torch.testing.assert_close(old.generate(words, lengths).frames, new.generate(words, lengths).frames)

    def guided(h):
        h["generation"] = {**h["generation"], "guidance": 1.0}

    with pytest.raises(ConfigError, match="model.generation.guidance=1.0 is retired"):
        load_module(_with_old_options(tokens_run / "checkpoints" / "last.ckpt", tmp_path, "g.ckpt", guided), "l2m")


@pytest.mark.slow
def test_step_generation_counts_no_sentence_of_several_steps_on_a_corpus_of_single_actions(tokens_run):
    from m2l_l2m.research.step_generation import step_generation

    result = step_generation(str(tokens_run), "test")
    assert result["seen"] == {"n": 0, "generated": None, "recorded": None}
    assert result["held_out"]["n"] == 0 and set(result["transitions"]) == {"generated", "recorded"}
    missed = step_generation(str(tokens_run), "test", misses=True)["misses"]
    assert missed == {"fewer": 0, "more": 0, "as_many": 0, "examples": [], "whose": {}}


@pytest.mark.slow
def test_the_paraphrase_set_is_generated_and_judged_with_its_unknown_words(tokens_run, tmp_path):
    from m2l_l2m.research.paraphrases import paraphrases

    result = paraphrases(str(tokens_run))  # the conf's default: unknown words read through WordNet
    assert result["n"] >= 60 and 0.0 <= result["judge"] <= 1.0 and 0.0 < result["unknown_share"] < 1.0
    strolls = next(r for r in result["rows"] if r["text"] == "a person strolls forward")
    assert strolls["read_as"] == {"strolls": "walks"} and strolls["unknown"] == [] and strolls["kind"] == "walk"
    assert result["vector_share"] == 0.0 and 0.0 < result["lexicon_share"] < 1.0
    two = "a person walks forward and then waves"  # written a clause at a time: two clauses
    (tmp_path / "one.json").write_text(f'[{{"text": "a person strolls forward", "kind": "walk"}}, '
                                       f'{{"text": "{two}", "kind": "walk"}}]')  # fmt: skip
    plain = paraphrases(str(tokens_run), tmp_path / "one.json", word_lexicon="none")
    strolls = next(r for r in plain["rows"] if r["text"] == "a person strolls forward")
    assert strolls["unknown"] == ["strolls"] and strolls["read_as"] == {} and plain["lexicon_share"] == 0.0
    assert [r["clauses"] for r in plain["rows"]] == [1, 2]


def test_the_count_forms_are_generated_and_counted_with_what_the_count_input_reads(tokens_run):
    from m2l_l2m.research.count_forms import count_forms

    result = count_forms(str(tokens_run))
    assert len(result["rows"]) == 38 and result["forms"]["all"]["n"] == 38
    thrice = next(r for r in result["rows"] if r["text"] == "a person jumps thrice")
    assert thrice["count"] == 3 and thrice["input"] in (None, 3)  # read only where "thrice" is in the vocabulary
    assert 0.0 <= result["forms"]["all"]["repeats"] <= 1.0
