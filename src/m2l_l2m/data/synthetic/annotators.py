"""The annotators' wording (a preset's ``wording="annotators"``): phrasings that KIT-ML's annotators
write and the grammar did not, drawn from the wording of its train captions
(``research/kitml_captions.py``, docs/language.md): a verb's noun ("makes a turn to the left",
"gives a kick", "makes a throwing gesture"), a gait that "starts to" ("starts to walk forward"),
the speed's adverb before the verb ("slowly walks forward"), a turn "clockwise" or
"counterclockwise", a push "from the front", and in a motion of several steps a "quarter turn" or a
"half turn" and a walk "back" after turning around.

None of it uses a verb or a phrasing of the paraphrase set (tests/fixtures/language/paraphrases.json:
"performs", "takes", "goes", "does" and "from behind" stay out), which must keep testing words that
no corpus writes (a test checks it). Without the option the grammar draws exactly as before.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

P_REWORD = 0.45
"""The share of an annotation's verb phrases written in an annotator's form, where the kind has one."""

NOUNS: dict[str, tuple[str, ...]] = {
    "turn": ("makes a turn",), "jump": ("makes a jump", "makes a small jump"), "kick": ("gives a kick", "makes a kick"),
    "bow": ("makes a bow", "makes a small bow"), "throw": ("makes a throwing gesture", "makes a throwing motion"),
    "wave": ("makes a waving gesture",),
    "walk": ("starts to walk", "starts walking"), "jog": ("starts to jog", "starts jogging"),
    "run": ("starts to run", "starts running"),
}  # fmt: skip
"""Per kind the verb phrases (present tense) that replace its verb; a kind's object goes with them."""
GERUNDS = {"makes": "making", "gives": "giving", "starts": "starting"}
"""The gerund of each verb the annotators' forms open with ("after making a turn, ...")."""
ADVERBS = ("slowly", "quickly", "rapidly")
"""Speed words that may stand before the verb."""
TURN_SENSES = {"right": "clockwise", "left": "counterclockwise"}
"""A turn's sense seen from above."""


def reword(kind: str, verb: str, objects: list[str], rest: list[str], spec_direction: str | None,
           rng: np.random.Generator) -> list[str]:  # fmt: skip
    """A verb phrase in an annotator's form, as words without the subject: ``verb`` (the grammar's
    present form, e.g. "turns"), the kind's ``objects`` (0 or 1 phrase), the ``rest`` (side,
    direction, speed and count phrases, in the grammar's order); unchanged where the draw keeps it.
    ``spec_direction``: the motion's direction (for a turn's sense and a push's origin)."""
    if rng.random() >= P_REWORD:
        return [verb, *objects, *rest]
    direction_words = {f"to the {spec_direction}", str(spec_direction), f"around to the {spec_direction}"}
    if kind == "turn" and spec_direction in TURN_SENSES and direction_words & set(rest) and rng.random() < 0.5:
        return [verb, *[TURN_SENSES[spec_direction] if w in direction_words else w for w in rest]]
    if kind == "pushed" and spec_direction == "backward":
        return [verb, *["from the front" if w in ("backward", "backwards") else w for w in rest]]
    adverb = next((w for w in rest if w in ADVERBS), None)
    if adverb is not None and rng.random() < 0.5:
        return [adverb, verb, *objects, *[w for w in rest if w != adverb]]
    if kind in NOUNS:
        options = NOUNS[kind]
        noun = options[int(rng.integers(len(options)))]
        keep = objects if kind in ("walk", "jog", "run") else []
        if kind == "turn":  # "makes a turn to the left", not "makes a turn around to the left"
            rest = [w.removeprefix("around ") for w in rest]
        return [noun, *keep, *rest]
    return [verb, *objects, *rest]


def as_gerund(phrase: str, gerunds: dict[str, str]) -> str | None:
    """An annotator's verb phrase with its verb as a gerund ("slowly making a turn"), or None where
    the phrase opens with none of the annotators' forms. ``gerunds``: the grammar's present -> gerund."""
    words = phrase.split()
    start = 1 if words and words[0] in ADVERBS else 0
    if len(words) <= start:
        return None
    verb = words[start]
    if verb in GERUNDS:
        return " ".join([*words[:start], GERUNDS[verb], *words[start + 1 :]])
    if start and verb in gerunds:
        return " ".join([*words[:start], gerunds[verb], *words[start + 1 :]])
    return None


def turn_in_steps(phrase: str, present: str, angle: float, direction: str, rng: np.random.Generator) -> str:
    """A turn of a sequence by its angle as annotators say it: "makes a half turn to the left", "makes a
    quarter turn" (``angle`` in radians, about pi or pi / 2); ``phrase`` where the draw keeps it."""
    if not phrase.startswith(present) or rng.random() >= P_REWORD:
        return phrase
    size = "half" if angle > 2.5 else "quarter"
    return f"makes a {size} turn" + (f" to the {direction}" if rng.random() < 0.6 else "")


def walks_back(clauses: Sequence[str], kinds: Sequence[str], directions: Sequence[str | None],
               angles: Sequence[float | None], rng: np.random.Generator) -> list[str]:  # fmt: skip
    """The clauses of a sequence with a walk forward after a turn around written "walks back", as
    KIT-ML's "walks forward, turns around and walks back"."""
    out = list(clauses)
    for k in range(1, len(out)):
        turned = kinds[k - 1] == "turn" and (angles[k - 1] or 0.0) > 2.5
        if turned and kinds[k] == "walk" and directions[k] == "forward" and rng.random() < 0.6:
            out[k] = "walks back"
    return out
