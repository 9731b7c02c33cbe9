"""Confusion tables of what descriptions name against the synthetic truth (m2l-eval)."""

from __future__ import annotations

import pytest

from m2l_l2m.data.synthetic import ATTRIBUTES, confusion
from m2l_l2m.evaluation.reports import confusion_markdown

DESCRIPTIONS = [
    "a person walks forward",  # right
    "a person walks forward",  # walked backward: wrong direction
    "a person walks",  # backward, direction not named
    "someone jogs backwards slowly",  # right direction; a jog described as a jog
    "a person waves with the left hand twice",  # the side of a wave: right; count 3 named 2
    "a person waves with the right hand",  # wrong side
]
TRUTHS = [
    {"kind": "walk", "side": None, "direction": "forward", "speed": "normal", "count": None},
    {"kind": "walk", "side": None, "direction": "backward", "speed": "normal", "count": None},
    {"kind": "walk", "side": None, "direction": "backward", "speed": "fast", "count": None},
    {"kind": "jog", "side": None, "direction": "backward", "speed": "slow", "count": None},
    {"kind": "wave", "side": "left", "direction": None, "speed": "normal", "count": 3},
    {"kind": "wave", "side": "left", "direction": None, "speed": "slow", "count": 2},
]


def test_scripted_confusion_tables() -> None:
    assert confusion(DESCRIPTIONS, TRUTHS, "direction") == {
        "backward": {"(none)": 1, "backward": 1, "forward": 1},
        "forward": {"forward": 1},
    }
    assert confusion(DESCRIPTIONS, TRUTHS, "side") == {"left": {"left": 1, "right": 1}}
    assert confusion(DESCRIPTIONS, TRUTHS, "kind") == {"jog": {"jog": 1}, "walk": {"walk": 3}, "wave": {"wave": 2}}
    assert confusion(DESCRIPTIONS, TRUTHS, "count") == {"2": {"(none)": 1}, "3": {"2": 1}}
    assert confusion(DESCRIPTIONS, TRUTHS, "speed")["slow"] == {"(none)": 1, "slow": 1}
    with pytest.raises(ValueError, match="attribute must be one of"):
        confusion(DESCRIPTIONS, TRUTHS, "colour")
    with pytest.raises(ValueError):
        confusion(DESCRIPTIONS[:2], TRUTHS, "kind")


def test_markdown_shows_backward_described_as_forward() -> None:
    tables = {key: confusion(DESCRIPTIONS, TRUTHS, key) for key in ATTRIBUTES}
    lines = confusion_markdown(tables, "test")
    assert lines[0] == "## What the rank-1 descriptions name (test), against the truth"
    start = lines.index("**direction** (rows: true; columns: named)")
    assert lines[start + 2] == "| true \\ named | backward | forward | (none) | correct |"
    assert lines[start + 4] == "| backward | **1** | 1 | 1 | 33% |"
    assert lines[start + 5] == "| forward |  | **1** |  | 100% |"
