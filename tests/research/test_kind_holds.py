"""Where the generated motions' holds come from, per kind (research/kind_holds.py)."""

from helpers import held_ramp

from m2l_l2m.research.kind_holds import hold_rows, motion_holds


def test_motion_holds_counts_the_inner_still_frames_and_the_longest_run():
    # the steps into frames 4-6 and 10-15 hold: by the 3-frame speed, frames 3-5 and 9-14 are still
    assert motion_holds(held_ramp([(4, 7), (10, 16)]), threshold=0.5) == (9, 6)
    assert motion_holds(held_ramp([(0, 5)]), threshold=0.5) == (0, 0)  # a rest at the start is no hold
    assert motion_holds(held_ramp([]), threshold=0.5) == (0, 0)


def test_hold_rows_give_each_kind_its_means_and_readable_share_per_side():
    holds = {
        "recorded": {"wave": [(2, 2), (0, 0)], "kick": [(4, 4)]},
        "rebuilt": {"wave": [(4, 4), (2, 2)], "kick": [(8, 8)]},
        "generated": {"wave": [(10, 9), (6, 6), (0, 0)]},
    }
    rows = hold_rows(holds, min_run=8)
    assert [r["kind"] for r in rows] == ["wave", "kick"]  # the most recorded motions first
    assert rows[0]["n"] == 2
    assert rows[0]["recorded"] == {"still": 1.0, "longest": 1.0, "readable": 0.0}
    assert rows[0]["generated"] == {"still": 5.33, "longest": 5.0, "readable": 0.333}
    assert rows[1]["rebuilt"] == {"still": 8.0, "longest": 8.0, "readable": 1.0}
    assert rows[1]["generated"] is None  # no sentence of it generated
