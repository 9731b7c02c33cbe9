"""research/kitml_captions.py: the wording of real KIT-ML train captions against the grammar's."""

from m2l_l2m.research.kitml_captions import caption_wording, main


def test_the_caption_counts_and_the_grammars_share_of_their_wording(capsys):
    out = caption_wording()
    assert (out["captions"], out["motions"], out["kept"], out["steps"], out["outside"]) == (246, 107, 148, 38, 60)
    assert list(out["kinds"])[:3] == ["walk", "turn", "pushed"]
    assert out["steps_read"] == 29  # "makes two steps forward", "goes forward" are not the grammar's walks
    everything, kept = out["wording"]["all"], out["wording"]["kept"]
    assert everything["tokens"] == 2295 and everything["verbs"] == 401
    # docs/language.md: 70.1 % of the word tokens and 61.6 % of the verbs are the grammar's
    assert (everything["token_share"], everything["verb_share"]) == (0.7011, 0.616)
    assert kept["token_share"] > everything["token_share"]
    # the annotators' wording writes more of them: 79.1 % of the kept captions' tokens, 80.4 % of their verbs
    widened = out["annotators_wording"]["kept"]
    assert (widened["token_share"], widened["verb_share"]) == (0.7906, 0.8039)
    assert main([]) == 0 and '"kept": 148' in capsys.readouterr().out
    assert main(["a", "b"]) == 2


def test_the_development_captions_are_other_train_motions_labelled_alike(capsys):
    import json

    from m2l_l2m.data.synthetic.spec import KINDS
    from m2l_l2m.research.kitml_captions import DEV_FIXTURE, FIXTURE

    dev, test = (json.loads(p.read_text()) for p in (DEV_FIXTURE, FIXTURE))
    ids = {r["id"] for r in dev["captions"]}
    assert len(dev["captions"]) == 165 and len(ids) == 67 and len(dev["missing"]) == 21
    assert not (ids | set(dev["missing"])) & ({r["id"] for r in test["captions"]} | set(test["missing"]))
    for row in dev["captions"]:  # exactly one label each, a kind of the corpus's
        assert sum(k in row for k in ("kind", "steps", "outside")) == 1, row
        assert row.get("kind", "walk") in KINDS and set(row.get("steps", [])) <= set(KINDS), row
    assert sum("kind" in r for r in dev["captions"]) == 102
    assert main(["--captions", "dev"]) == 2 and "dev needs L2M_RUN" in capsys.readouterr().err
    assert main(["--captions", "val"]) == 2


def test_each_judged_caption_prints_on_a_line_with_its_reading_and_clauses(capsys):
    from types import SimpleNamespace

    import torch

    from m2l_l2m.data.text import Vocabulary
    from m2l_l2m.lit.l2m_tokens_module import L2MTokensModule
    from m2l_l2m.research.paraphrases import clause_count, print_rows

    print_rows([{"text": "a person performs a squat", "kind": "squat", "judged": "jump", "unknown": ["performs"],
                 "by_vector": [], "read_as": {"squat": "squats"}, "clauses": 2}])  # fmt: skip
    line = capsys.readouterr().out
    assert line.startswith("--      squat judged       jump | a person performs a squat | unknown: performs")
    assert line.rstrip().endswith("read: squat as squats | clauses: 2")
    vocab = Vocabulary(["PAD", "SOS", "EOS", "UNK", "a", "person", "walks", "and", "then", "waves"])
    ids = torch.tensor(vocab.encode(["a", "person", "walks", "and", "then", "waves"]))
    writer = SimpleNamespace(vocab=vocab, clause_openers=frozenset({"walks", "waves"}),
                             generation_config=SimpleNamespace(steps="clauses"))  # fmt: skip
    writer.clauses = lambda tokens: L2MTokensModule.clauses(writer, tokens)  # the token model's own splitting
    assert clause_count(writer, ids) == 2
    writer.generation_config.steps = "sentence"
    assert clause_count(writer, ids) == 1
    assert clause_count(SimpleNamespace(), ids) == 1  # the mixture model writes a sentence whole
