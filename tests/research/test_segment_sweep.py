"""The sweep of a step head's segmentation settings (research/segment_sweep.py)."""

from types import SimpleNamespace

import pytest

from m2l_l2m.models.step_kinds_starts import KindStartHead
from m2l_l2m.research import runs, segment_describe
from m2l_l2m.research.segment_sweep import main, mean_rows, setting_grid, sweep_run


def fake_describer(monkeypatch, head):
    """A describer whose head's cuts are its settings, read back by a fake ``learnt_cuts``."""
    module = SimpleNamespace(model=SimpleNamespace(step_head=head), describe_many=lambda motions, steps: ["whole"])
    monkeypatch.setattr(runs, "load_describer", lambda run: (module, SimpleNamespace(factor=10)))
    monkeypatch.setattr(segment_describe, "several_step_motions", lambda dm, split: ([], [], []))

    def learnt(module, motions, whole, truths, factor):
        h = module.model.step_head
        seen = {"n": 4, "in_order": h.shortest / 10}
        return {"cuts_right": h.penalty / 100, "learnt": {"seen": seen, "held_out": {"n": 0, "in_order": 0.0}}}, [], []

    monkeypatch.setattr(segment_describe, "learnt_cuts", learnt)
    return module


def test_each_setting_is_read_with_the_head_s_own_values_beside_it_and_then_restored(monkeypatch):
    head = KindStartHead(4, 3)
    fake_describer(monkeypatch, head)
    grid = setting_grid({"shortest": [6, 10]})
    rows = sweep_run("RUN", "val", grid)
    assert rows == [
        {"cuts_right": 0.2, "seen": 0.6, "held_out": None},
        {"cuts_right": 0.2, "seen": 1.0, "held_out": None},
    ]
    assert (head.shortest, head.penalty, head.start_weight) == (8, 20.0, 1.0)


def test_a_describer_without_a_head_or_a_setting_its_head_lacks_is_refused(monkeypatch):
    from m2l_l2m.models.step_kinds import StepKindHead

    fake_describer(monkeypatch, None)
    with pytest.raises(ValueError, match="no step head"):
        sweep_run("RUN", "val", [{}])
    fake_describer(monkeypatch, StepKindHead(4, 3))
    with pytest.raises(ValueError, match="no setting 'start_weight'"):
        sweep_run("RUN", "val", [{"start_weight": 2.0}])


def test_the_means_and_lowest_leave_out_runs_without_such_orders():
    rows = mean_rows([[{"seen": 0.8, "held_out": None}], [{"seen": 0.9, "held_out": 1.0}]], [{}])
    assert rows[0]["mean"] == {"seen": 0.85, "held_out": 1.0} and rows[0]["lowest"] == {"seen": 0.8, "held_out": 1.0}


def test_a_value_that_is_not_a_number_is_refused(capsys):
    assert main(["RUN", "--shortest", "6,eight"]) == 2
    assert "invalid literal" in capsys.readouterr().err
