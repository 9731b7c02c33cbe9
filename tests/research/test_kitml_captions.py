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
