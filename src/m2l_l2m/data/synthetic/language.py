"""Annotations for synthetic motions, and reading the motion's parameters back out of a sentence.

The grammar writes what crowd-sourced annotators write: varied subjects ("a person", "someone"),
tenses ("walks", "is walking"), optional detail (side, direction, speed and count are often left
out), and noise (capitals, punctuation, double spaces, misspellings from the normaliser's table).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from m2l_l2m.data.synthetic.annotators import as_gerund, reword, turn_in_steps, walks_back
from m2l_l2m.data.synthetic.spec import MotionSpec
from m2l_l2m.data.text import named_count, spelling_corrections, tokenize

SUBJECTS = ("a person", "a human", "someone", "the subject", "a man", "a woman", "the person", "somebody")
PRONOUNS = ("the", "his", "her", "their")

VERBS: dict[str, tuple[str, str]] = {
    "walk": ("walks", "is walking"), "jog": ("jogs", "is jogging"), "run": ("runs", "is running"),
    "wave": ("waves", "is waving"), "wipe": ("wipes", "is wiping"), "stir": ("stirs", "is stirring"),
    "throw": ("throws", "is throwing"), "raise_arms": ("raises", "is raising"), "kick": ("kicks", "is kicking"),
    "stomp": ("stomps", "is stomping"), "squat": ("squats down", "is squatting"), "bow": ("bows", "is bowing"),
    "jump": ("jumps", "is jumping"), "turn": ("turns", "is turning"), "pushed": ("is pushed", "gets pushed"),
}  # fmt: skip
OBJECTS: dict[str, tuple[str, ...]] = {
    "wipe": ("a table", "the table", "a surface", "something"), "stir": ("something", "in a bowl", "a pot", ""),
    "throw": ("something", "a ball", "an object"), "kick": ("", "something", "a ball"), "wave": ("", "", "hello"),
}  # fmt: skip
HAND_KINDS = ("wave", "wipe", "stir", "throw")
FOOT_KINDS = ("kick", "stomp")
DIRECTION_WORDS = {
    "forward": ("forward", "forwards", "straight forward"), "backward": ("backward", "backwards"),
    "left": ("to the left", "sideways to the left", "left"),
    "right": ("to the right", "sideways to the right", "right"),
    "circle": ("in a circle", "around in a circle", "in a big circle"),
}  # fmt: skip
SPEED_WORDS = {
    "slow": ("slowly", "very slowly", "at a slow pace"), "fast": ("quickly", "fast", "rapidly", "at a fast pace"),
    "normal": ("at normal speed", "at a normal pace"),
}  # fmt: skip
NUMBER_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5}
COUNT_WORDS = {1: ("once", "one time"), 2: ("twice", "two times")}

# Reading back: the word forms of each kind (the first one found in a sentence decides).
KIND_LEXICON: dict[str, str] = {}
for _kind, _forms in {
    "walk": "walk walks walking", "jog": "jog jogs jogging", "run": "run runs running",
    "wave": "wave waves waving", "wipe": "wipe wipes wiping", "stir": "stir stirs stirring",
    "throw": "throw throws throwing", "raise_arms": "raise raises raising lift lifts lifting",
    "kick": "kick kicks kicking", "stomp": "stomp stomps stomping", "squat": "squat squats squatting",
    "bow": "bow bows bowing", "jump": "jump jumps jumping", "turn": "turn turns turning",
    "pushed": "push pushed pushes",
}.items():  # fmt: skip
    for _form in _forms.split():
        KIND_LEXICON[_form] = _kind
DIRECTIONAL_KINDS = ("walk", "jog", "run", "jump", "turn", "pushed")
SPEED_LEXICON = {"slowly": "slow", "slow": "slow", "quickly": "fast", "fast": "fast", "rapidly": "fast",
                 "quick": "fast", "normal": "normal", "normally": "normal"}  # fmt: skip
ATTRIBUTES = ("kind", "side", "direction", "speed", "count")


WORDINGS = ("grammar", "annotators")
"""What a corpus's annotations are written in: the grammar, or with the annotators' forms too
(:mod:`~m2l_l2m.data.synthetic.annotators`)."""


def describe(spec: MotionSpec, rng: np.random.Generator, wording: str = "grammar") -> str:
    """One noisy annotation of a motion (``wording``: one of :data:`WORDINGS`)."""
    return add_noise(clean_description(spec, rng, wording=wording), rng)


def clean_description(spec: MotionSpec, rng: np.random.Generator, full: bool = False, wording: str = "grammar") -> str:
    """A lower-case annotation without noise; ``full`` names every parameter the motion has (and
    keeps the grammar's wording)."""
    if wording not in WORDINGS:
        raise ValueError(f"wording must be one of {', '.join(WORDINGS)}, got {wording!r}")

    def pick(options: Sequence[str]) -> str:
        return str(options[int(rng.integers(len(options)))])

    def named(p: float) -> bool:
        return full or rng.random() < p

    kind = spec.kind
    subject = pick(SUBJECTS)
    progressive = rng.random() < 0.35
    words = [subject, VERBS[kind][int(progressive)]]
    pronoun = pick(PRONOUNS)
    if kind == "raise_arms":
        if spec.side == "both":
            words.append(pick(("both arms", f"{pronoun} arms" if pronoun != "the" else "both arms")))
        elif named(0.8):
            words.append(f"{pronoun} {spec.side} arm")
        else:
            words.append("an arm")
    elif kind in OBJECTS and (obj := pick(OBJECTS[kind])):
        words.append(obj)
    objects = len(words) - 2
    if spec.side is not None and kind != "raise_arms" and named(0.7):
        if spec.side == "both":
            words.append("with both hands")
        else:
            limb = pick(("foot", "leg")) if kind in FOOT_KINDS else pick(("hand", "arm", "hand"))
            words.append(f"{pick(('with', 'with', 'using'))} {pronoun} {spec.side} {limb}")
    if spec.direction is not None and named(0.8):
        phrase = pick(DIRECTION_WORDS[spec.direction])
        if kind == "turn":
            phrase = pick((f"to the {spec.direction}", spec.direction, f"around to the {spec.direction}"))
        words.append(phrase)
    tail: list[str] = []
    if named(0.6 if spec.speed != "normal" else 0.1):
        tail.append(pick(SPEED_WORDS[spec.speed]))
    if spec.count is not None and named(0.6):
        tail.append(count_phrase(spec.count, rng))
    rng.shuffle(tail)
    words += tail
    if kind in ("walk", "jog", "run") and not full and rng.random() < 0.1:
        words.append(pick(("and stops", "and then stands still")))
    if wording == "annotators" and not full and not progressive:
        words = [subject, *reword(kind, words[1], words[2 : 2 + objects], words[2 + objects :], spec.direction, rng)]
    return " ".join(words)


def count_phrase(count: int, rng: np.random.Generator) -> str:
    if count in COUNT_WORDS and rng.random() < 0.7:
        options = COUNT_WORDS[count]
        return options[int(rng.integers(len(options)))]
    number = next(w for w, n in NUMBER_WORDS.items() if n == count) if rng.random() < 0.7 else str(count)
    return f"{number} times"


def add_noise(sentence: str, rng: np.random.Generator) -> str:
    """Annotator noise: a misspelling, capitals, a full stop, double and trailing spaces."""
    words = sentence.split(" ")
    misspell = _misspellings()
    candidates = [i for i, w in enumerate(words) if w in misspell]
    if candidates and rng.random() < 0.2:
        i = candidates[int(rng.integers(len(candidates)))]
        options = misspell[words[i]]
        words[i] = options[int(rng.integers(len(options)))]
    if rng.random() < 0.03:
        i = int(rng.integers(len(words)))
        words[i] = words[i].upper()
    if rng.random() < 0.07:
        i = int(rng.integers(len(words)))
        words[i] += " "
    text = " ".join(words)
    if rng.random() < 0.65:
        text = text[0].upper() + text[1:]
    if rng.random() < 0.55:
        text += "."
    elif rng.random() < 0.05:
        text += "!"
    if rng.random() < 0.12:
        text += " "
    return text


def _misspellings() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for wrong, right in sorted(spelling_corrections().items()):
        out.setdefault(right, []).append(wrong)
    return out


def attributes(sentence: str) -> dict[str, str | int | None]:
    """The kind, side, direction, speed and count a sentence names; None for what it leaves out.

    >>> attributes("Someone is waving with his LEFT hand twice.")
    {'kind': 'wave', 'side': 'left', 'direction': None, 'speed': None, 'count': 2}
    """
    tokens = tokenize(sentence)
    out: dict[str, str | int | None] = dict.fromkeys(ATTRIBUTES)
    out["kind"] = next((KIND_LEXICON[t] for t in tokens if t in KIND_LEXICON), None)
    lateral = "both" if "both" in tokens else "left" if "left" in tokens else "right" if "right" in tokens else None
    if lateral is None and {"arms", "hands"} & set(tokens):
        lateral = "both"  # "raises his arms"
    if out["kind"] in DIRECTIONAL_KINDS:
        if "circle" in tokens:
            out["direction"] = "circle"
        elif {"forward", "forwards"} & set(tokens):
            out["direction"] = "forward"
        elif {"backward", "backwards"} & set(tokens):
            out["direction"] = "backward"
        elif lateral in ("left", "right"):
            out["direction"] = lateral
        elif out["kind"] == "turn" and {"clockwise", "counterclockwise"} & set(tokens):
            out["direction"] = "left" if "counterclockwise" in tokens else "right"
        elif out["kind"] == "pushed" and "front" in tokens:
            out["direction"] = "backward"  # pushed from the front
    else:
        out["side"] = lateral
    out["speed"] = next((SPEED_LEXICON[t] for t in tokens if t in SPEED_LEXICON), None)
    out["count"] = named_count(tokens)
    return out


def semantic_accuracy(
    descriptions: Sequence[str], truths: Sequence[Mapping[str, str | int | None]]
) -> dict[str, float | int | None]:
    """How often descriptions name the true parameters of their motions.

    ``kind``: share of all descriptions naming the right kind. ``side``/``direction``/``speed``/
    ``count``: share right among the descriptions that name that parameter (None where none does);
    ``<name>_named`` counts those. ``n``: the number of descriptions.
    """
    if len(descriptions) != len(truths):
        raise ValueError(f"{len(descriptions)} descriptions for {len(truths)} motions")
    read = [attributes(d) for d in descriptions]
    out: dict[str, float | int | None] = {"n": len(read)}
    out["kind"] = float(np.mean([r["kind"] == t["kind"] for r, t in zip(read, truths)])) if read else None
    for key in ("side", "direction", "speed", "count"):
        hits = [r[key] == t.get(key) for r, t in zip(read, truths) if r[key] is not None]
        out[key] = float(np.mean(hits)) if hits else None
        out[f"{key}_named"] = len(hits)
    return out


def confusion(
    descriptions: Sequence[str], truths: Sequence[Mapping[str, str | int | None]], key: str
) -> dict[str, dict[str, int]]:
    """What descriptions name for one attribute, against the truth: ``{true value: {named value:
    count}}``, where ``"(none)"`` counts the descriptions that name no value. Motions for which the
    attribute does not apply (the side of a walk) are left out. Rows and columns in sorted order.

    >>> confusion(["a person walks backwards", "a person walks"], [{"direction": "forward"}] * 2, "direction")
    {'forward': {'(none)': 1, 'backward': 1}}
    """
    if key not in ATTRIBUTES:
        raise ValueError(f"attribute must be one of {', '.join(ATTRIBUTES)}, got {key!r}")
    table: dict[str, dict[str, int]] = {}
    for description, truth in zip(descriptions, truths, strict=True):
        if truth.get(key) is None:
            continue
        named = attributes(description)[key]
        row = table.setdefault(str(truth[key]), {})
        column = "(none)" if named is None else str(named)
        row[column] = row.get(column, 0) + 1
    return {t: dict(sorted(row.items())) for t, row in sorted(table.items())}


# -- motions of several steps ---------------------------------------------------------------------------

GERUNDS: dict[str, str] = {
    "walk": "walking", "jog": "jogging", "run": "running", "wave": "waving", "wipe": "wiping",
    "stir": "stirring", "throw": "throwing", "raise_arms": "raising", "kick": "kicking", "stomp": "stomping",
    "squat": "squatting down", "bow": "bowing", "jump": "jumping", "turn": "turning", "pushed": "being pushed",
}  # fmt: skip
PRONOUN_SUBJECTS = ("he", "she", "the person")
STOP_TAILS = (" and stops", " and then stands still")
TWO_STEPS = ("{s} {a} and then {b}", "{s} {a}, then {b}", "{s} first {a}, then {b}", "{s} {a}. afterwards {p} {b}",
             "after {ga}, {s} {b}", "{s} {a} and {b}", "{s} {a} and afterwards {b}")  # fmt: skip
THREE_STEPS = ("{s} {a}, {b} and finally {c}", "{s} {a}, then {b} and then {c}", "{s} first {a}, then {b}, and "
               "finally {c}", "{s} {a}, {b} and {c}", "{s} {a} and then {b}. finally {p} {c}")  # fmt: skip


def step_clause(spec: MotionSpec, rng: np.random.Generator, turn_angle: float | None = None,
                last: bool = True, wording: str = "grammar") -> tuple[str, str]:  # fmt: skip
    """(the step as a verb phrase without its subject, "turns to the left slowly"; the same with the
    verb as a gerund, "turning to the left slowly"). Only the last step may end in "and stops"."""
    sentence = clean_description(spec, rng, wording=wording)
    subject = next(s for s in sorted(SUBJECTS, key=len, reverse=True) if sentence.startswith(s + " "))
    phrase = sentence[len(subject) + 1 :]
    if not last:
        phrase = next((phrase.removesuffix(t) for t in STOP_TAILS if phrase.endswith(t)), phrase)
    present, progressive = VERBS[spec.kind]
    if wording == "annotators" and spec.kind == "turn" and turn_angle is not None:
        phrase = turn_in_steps(phrase, present, turn_angle, str(spec.direction), rng)
    reworded = as_gerund(phrase, {VERBS[k][0]: g for k, g in GERUNDS.items()}) if wording == "annotators" else None
    if reworded is not None:
        return phrase, reworded
    turned_around = spec.kind == "turn" and turn_angle is not None and turn_angle > 3.0 and "around" not in phrase
    if turned_around and rng.random() < 0.6:  # a turn of 180 degrees: "turns around"
        phrase = phrase.replace(present, f"{present} around", 1).replace(progressive, f"{progressive} around", 1)
    verb = progressive if phrase.startswith(progressive) else present
    return phrase, GERUNDS[spec.kind] + phrase[len(verb) :]


def describe_steps(specs: Sequence[MotionSpec], rng: np.random.Generator,
                   turn_angles: Sequence[float | None] | None = None, wording: str = "grammar") -> str:  # fmt: skip
    """One noisy annotation of a motion of 2 or 3 steps, the steps in order joined as annotators
    join them ("X and then Y", "first X, then Y", "after X-ing, Y", "X, Y and finally Z", ...)."""
    angles = list(turn_angles or [None] * len(specs))
    clauses = [step_clause(s, rng, a, last=i == len(specs) - 1, wording=wording)
               for i, (s, a) in enumerate(zip(specs, angles))]  # fmt: skip
    if wording == "annotators":
        kinds, directions = [s.kind for s in specs], [s.direction for s in specs]
        backs = walks_back([c[0] for c in clauses], kinds, directions, angles, rng)
        clauses = [(b, "walking back") if b != c[0] else c for b, c in zip(backs, clauses)]
    templates = TWO_STEPS if len(specs) == 2 else THREE_STEPS
    if len(specs) not in (2, 3):
        raise ValueError(f"a description joins 2 or 3 steps, got {len(specs)}")
    template = templates[int(rng.integers(len(templates)))]
    fields = {"s": SUBJECTS[int(rng.integers(len(SUBJECTS)))], "p": PRONOUN_SUBJECTS[int(rng.integers(3))],
              "a": clauses[0][0], "ga": clauses[0][1], "b": clauses[1][0]}  # fmt: skip
    if len(specs) == 3:
        fields["c"] = clauses[2][0]
    return add_noise(template.format(**fields), rng)


def read_steps(sentence: str) -> list[dict[str, str | int | None]]:
    """The steps a sentence names, in order: a step starts at each word of a kind, and what follows
    up to the next one is read by :func:`attributes`.

    >>> [s["kind"] for s in read_steps("A person walks forward, turns around and walks back.")]
    ['walk', 'turn', 'walk']
    """
    tokens = tokenize(sentence)
    starts = [i for i, t in enumerate(tokens) if t in KIND_LEXICON]
    if not starts:
        return []
    bounds = [*starts[1:], len(tokens)]
    return [attributes(" ".join(tokens[a:b])) for a, b in zip(starts, bounds)]


def steps_in_order(sentence: str, truths: Sequence[Mapping[str, str | int | None]]) -> bool:
    """Whether a sentence names exactly the true steps' kinds, in their order."""
    return [s["kind"] for s in read_steps(sentence)] == [t["kind"] for t in truths]


def step_accuracy(
    descriptions: Sequence[str], truths: Sequence[Mapping[str, object]]
) -> dict[str, dict[str, float | int | None]]:
    """How often descriptions of motions of several steps name their steps in order (every kind,
    nothing more, in the true order: :func:`steps_in_order`), over the motions whose order training
    saw (``seen``) and over those it kept out (``held_out``): ``{group: {"n", "in_order", "both_kinds"
    (every true kind named, in any order)}}``; ``in_order`` None for a group without motions."""
    groups: dict[str, list[tuple[bool, bool]]] = {"seen": [], "held_out": []}
    for description, truth in zip(descriptions, truths, strict=True):
        steps = truth.get("steps")
        if not steps:
            continue
        named = [s["kind"] for s in read_steps(description)]
        kinds = [s["kind"] for s in steps]  # type: ignore[index]
        hit = (named == kinds, set(kinds) <= set(named))
        groups["held_out" if truth.get("held_out") else "seen"].append(hit)
    return {name: {"n": len(hits), "in_order": float(np.mean([h[0] for h in hits])) if hits else None,
                   "both_kinds": float(np.mean([h[1] for h in hits])) if hits else None}
            for name, hits in groups.items()}  # fmt: skip
