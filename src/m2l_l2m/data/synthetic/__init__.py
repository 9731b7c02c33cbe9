"""The embedded synthetic motion-language corpus, written in the KIT-ML release layout.

``generate_release`` writes a corpus; ``ensure_release`` generates one on first use;
``attributes`` reads the parameters a sentence names; ``semantic_accuracy`` scores descriptions and
``confusion`` tabulates what they name against the truth.
"""

from m2l_l2m.data.synthetic.language import ATTRIBUTES, attributes, confusion, semantic_accuracy
from m2l_l2m.data.synthetic.release import PRESETS, ensure_release, generate_release
from m2l_l2m.data.synthetic.spec import KINDS, MotionSpec

__all__ = [
    "ATTRIBUTES",
    "KINDS",
    "PRESETS",
    "MotionSpec",
    "attributes",
    "confusion",
    "ensure_release",
    "generate_release",
    "semantic_accuracy",
]
