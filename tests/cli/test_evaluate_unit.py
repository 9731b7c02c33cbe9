import pytest

from m2l_l2m.checkpoints import CheckpointError
from m2l_l2m.evaluation.common import check_vocabulary
from m2l_l2m.evaluation.reports import results_markdown
from m2l_l2m.metrics.baselines import most_frequent_sentence, nearest_neighbour_descriptions
from m2l_l2m.metrics.bleu import RankedBleu, corpus_bleu


def test_vocabulary_mismatch_names_the_difference():
    words = ["PAD", "SOS", "EOS", "UNK", "a", "walks"]
    check_vocabulary(words, list(words), "m.ckpt")
    with pytest.raises(CheckpointError, match=r"does not match checkpoint m.ckpt .*id 5: 'walks' vs 'runs'"):
        check_vocabulary(words, words[:5] + ["runs"], "m.ckpt")


def test_ranked_bleu_accumulates_corpus_statistics():
    bleu = RankedBleu(ranks=2)
    refs = [["a person walks forward slowly"], ["someone waves with the left hand"]]
    bleu.update([["a person walks forward slowly", "a person runs"]], refs[:1])
    bleu.update([["someone waves with the left hand", "someone waves"]], refs[1:])
    first, second = bleu.compute()
    assert first == pytest.approx(1.0)
    assert second < first
    one_shot = corpus_bleu(["a person runs", "someone waves"], refs)
    assert second == pytest.approx(one_shot)
    with pytest.raises(ValueError):
        bleu.update([["a", "b"]], [])


def test_baselines():
    assert most_frequent_sentence([["a b", "c d"], ["c d"], ["a b"], ["c d"]]) == "c d"
    import torch

    train = [torch.zeros(5, 2), torch.ones(5, 2) * 3]
    got = nearest_neighbour_descriptions([torch.ones(4, 2) * 2.5], train, [["zero"], ["three"]])
    assert got == ["three"]
    assert nearest_neighbour_descriptions([train[1]], train, [["zero"], ["three"]], exclude=[1]) == ["zero"]


def test_results_markdown_has_the_paper_layout():
    baselines = {"test": {"most_frequent_sentence": 0.1, "nearest_neighbour": 0.2}}
    text = results_markdown({"bleu": {"train": [0.5, 0.4], "test": [0.3, 0.2]}, "baselines": baselines}, 2)
    assert (
        "| split | 1st | 2nd |" in text
        and "| Train | 0.5000 | 0.4000 |" in text
        and "| Test | 0.1000 | 0.2000 |" in text
    )


def test_finish_wandb_closes_a_run_and_never_imports_wandb_for_none(monkeypatch: pytest.MonkeyPatch):
    import sys
    import types

    from m2l_l2m.cli.hydra_app import finish_wandb

    monkeypatch.delitem(sys.modules, "wandb", raising=False)
    finish_wandb()  # a csv-only run: wandb was never imported, so there is no run to close
    assert "wandb" not in sys.modules
    finished = []
    fake = types.SimpleNamespace(run=object(), finish=lambda: finished.append(True))
    monkeypatch.setitem(sys.modules, "wandb", fake)
    finish_wandb()
    assert finished == [True]
    fake.run = None
    finish_wandb()  # no run open: nothing to finish
    assert finished == [True]
