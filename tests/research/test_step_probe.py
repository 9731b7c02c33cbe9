"""The probe of a describer's encoder (research/step_probe.py): its cuts and what counts as right."""

from m2l_l2m.research.step_probe import cuts_right, how_cut, main, probe_cuts


def test_the_probe_cuts_where_its_runs_change_kind_after_merging_short_ones():
    kinds = ["walk"] * 12 + ["jog"] * 3 + ["walk"] * 5 + ["wave"] * 10
    assert probe_cuts(kinds) == [20]  # the 3 jogs join the walk
    assert probe_cuts(["walk"] * 9) == []


def test_a_cut_is_right_within_half_a_second_of_the_true_start():
    truth = {"steps": [{"kind": "walk", "span": [0, 130]}, {"kind": "wave", "span": [120, 300]}]}
    assert cuts_right([12], truth, 10) and cuts_right([17], truth, 10)
    assert not cuts_right([18], truth, 10)
    assert not cuts_right([12, 20], truth, 10) and not cuts_right([], truth, 10)


def test_a_miss_is_told_by_how_it_cuts():
    truth = {"steps": [{"kind": "walk", "span": [0, 130]}, {"kind": "wave", "span": [120, 300]}]}
    assert [how_cut(c, truth, 10) for c in ([12], [12, 20], [], [30])] == ["right", "more", "fewer", "off"]


def test_only_the_segmentation_s_settings_are_read(capsys):
    assert main(["RUN", "val", "threshold=0.5"]) == 2
    assert "unknown settings: threshold" in capsys.readouterr().err


def test_a_head_is_cut_with_the_settings_given_and_refuses_one_it_lacks(monkeypatch):
    from types import SimpleNamespace

    import pytest

    from m2l_l2m.decoding import segment_describe
    from m2l_l2m.models.step_kinds import StepKindHead
    from m2l_l2m.research.step_probe import frame_errors, head_cuts_with

    head = StepKindHead(4, 3)
    module = SimpleNamespace(model=SimpleNamespace(step_head=head))
    monkeypatch.setattr(segment_describe, "motion_cuts", lambda model, motions: [[model.step_head.shortest]])
    assert head_cuts_with(module, [], {"penalty": "5", "shortest": "11"}) == [[11]]
    assert head.penalty == 5.0 and isinstance(head.shortest, int)
    with pytest.raises(ValueError, match="no setting 'start_weight'"):
        head_cuts_with(module, [], {"start_weight": "2"})
    errors = frame_errors([["walk"] * 10 + ["jog"] * 10], [["walk"] * 12 + ["run"] * 8], [[12.0]])
    # frames 7-17 lie within 0.5 s of the start: 8 of the 11 missed; elsewhere 18 and 19 (of 9)
    assert errors == {"near_starts": 0.7273, "elsewhere": 0.2222, "confusions": {"run > jog": 2}}
