"""The describer a step at a time: the motions it misses (research/segment_describe.py, --misses)."""

from m2l_l2m.research.segment_describe import main, missed_motions, misses_by_kind

TRUTHS = [
    {"steps": [{"kind": "walk", "span": [0, 200]}, {"kind": "wave", "span": [180, 400]}]},
    {"steps": [{"kind": "turn", "span": [0, 210]}, {"kind": "bow", "span": [205, 470]}], "held_out": True},
]


def test_a_motion_is_listed_where_either_description_misses_with_its_starts_and_cuts():
    oracle = ["a man walks forward and then waves", "a man turns around and then bows"]
    learnt = ["a man walks forward and then waves", "a man bows"]
    assert missed_motions(TRUTHS, oracle, learnt, [[19], []], factor=10) == [
        {"steps": "turn>bow", "held_out": True, "true_starts": [20], "oracle": oracle[1], "oracle_right": True,
         "cuts": [], "learnt": "a man bows", "learnt_right": False},
    ]  # fmt: skip


def test_without_a_head_only_the_oracle_descriptions_decide():
    oracle = ["a man waves and then walks forward", "a man turns around and then bows"]
    missed = missed_motions(TRUTHS, oracle, None, None, factor=10)
    assert [m["steps"] for m in missed] == ["walk>wave"] and "learnt" not in missed[0]
    assert missed[0]["true_starts"] == [18]


def test_an_unknown_option_is_refused(capsys):
    assert main(["run", "--missing"]) == 2
    assert "unknown option --missing" in capsys.readouterr().err


def test_the_misses_by_kind_count_the_seen_orders_only():
    truths = [*TRUTHS, {"steps": [{"kind": "walk", "span": [0, 90]}, {"kind": "bow", "span": [80, 300]}]}]
    oracle = ["a man walks forward and then waves", "a man bows", "a man walks forward"]
    missed = missed_motions(truths, oracle, None, None, factor=10)
    assert [m["steps"] for m in missed] == ["turn>bow", "walk>bow"]
    assert misses_by_kind(truths, missed, "oracle_right") == {
        "bow": {"motions": 1, "missed": 1},
        "walk": {"motions": 2, "missed": 1},
        "wave": {"motions": 1, "missed": 0},
    }  # turn>bow is held out
