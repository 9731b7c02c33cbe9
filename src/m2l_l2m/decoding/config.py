"""The decoding settings of the three models, one validated dataclass each, their defaults written once.

Each is a dataclass: unknown keys and bad values are refused when it is built, naming the
key (``model.generation.end must be one of ...``), so a misspelt setting fails before training
starts, not at the first round trip. The modules keep theirs in the checkpoint's hyperparameters;
``m2l-eval`` and the commands override it with :meth:`CheckedConfig.replace`.

The same classes are Hydra's schema for the ``generation`` / ``decoding`` node of the model
configs (:func:`register_configs`), so the YAML files name no default of their own and an override
of a key that does not exist (``model.generation.widht=3``) is refused when the config is composed.

This module imports nothing heavy (no torch): the Hydra apps register the schemas before composing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar, TypeVar

from m2l_l2m.errors import ConfigError

C = TypeVar("C", bound="CheckedConfig")

MOTION_ENDS = ("flag", "flag_per_hypothesis", "duration")
TOKEN_STRATEGIES = ("beam", "sample")
TOKEN_ENDS = ("eos", "duration")
TOKEN_STEPS = ("sentence", "clauses")
DESCRIPTION_STEPS = ("segments", "whole")
STEP_RESTS = ("cut", "keep")
STEP_JOINS = ("fade", "settle")
TOKEN_RANKS = ("score", "consensus")


@dataclass
class CheckedConfig:
    """Validation shared by the decoding settings: :meth:`from_dict`, :meth:`replace`, :meth:`to_dict`."""

    prefix: ClassVar[str] = "model.generation"

    @classmethod
    def from_dict(cls: type[C], values: Mapping[str, Any] | None) -> C:
        """From a config mapping; None values are left at their defaults.

        :raises ConfigError: naming an unknown key or a bad value.
        """
        values = {k: v for k, v in (values or {}).items() if v is not None}
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"unknown {cls.prefix} key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**values)

    def replace(self: C, **overrides: Any) -> C:
        """A copy with ``overrides`` (None values ignored), validated again."""
        return type(self).from_dict({**asdict(self), **{k: v for k, v in overrides.items() if v is not None}})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    # -- checks for __post_init__ ---------------------------------------------------------------------
    def _integer(self, name: str, low: int) -> None:
        value = getattr(self, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ConfigError(f"{self.prefix}.{name} must be an integer >= {low}, got {value!r}")

    def _number(self, name: str, low: float, high: float | None = None, low_open: bool = False) -> None:
        value = getattr(self, name)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and (value > low if low_open else value >= low) and (high is None or value <= high)
        if not ok:
            bounds = f"{'>' if low_open else '>='} {low}" + ("" if high is None else f" and <= {high}")
            raise ConfigError(f"{self.prefix}.{name} must be a number {bounds}, got {value!r}")

    def _choice(self, name: str, choices: tuple[str, ...]) -> None:
        if getattr(self, name) not in choices:
            raise ConfigError(f"{self.prefix}.{name} must be one of {', '.join(choices)}, got {getattr(self, name)!r}")

    def _flag(self, name: str) -> None:
        if not isinstance(getattr(self, name), bool):
            raise ConfigError(f"{self.prefix}.{name} must be true or false, got {getattr(self, name)!r}")


@dataclass
class DescriptionConfig(CheckedConfig):
    """How motion to language writes W descriptions of a motion (``model.decoding``; paper section 4.2).

    :ivar width: beam width W: W ranked descriptions.
    :ivar max_length: words, EOS included.
    :ivar length_penalty: GNMT alpha for the final ranking; 0 (off) as in the paper.
    :ivar steps: ``segments`` (a describer with a step head describes the motion's steps one at a
        time, :mod:`~m2l_l2m.decoding.segment_describe`; without one as ``whole``) or ``whole``.
    """

    prefix: ClassVar[str] = "model.decoding"

    width: int = 5
    max_length: int = 40
    length_penalty: float = 0.0
    steps: str = "segments"

    def __post_init__(self) -> None:
        self._choice("steps", DESCRIPTION_STEPS)
        self._integer("width", 1)
        self._integer("max_length", 1)
        self._number("length_penalty", 0.0)


@dataclass
class MotionGenerationConfig(CheckedConfig):
    """How the mixture-density model writes W motions for a sentence (``model.generation``; paper
    section 4.3: the sampling beam search).

    :ivar width: beam width W: W ranked motions.
    :ivar samples: candidate frames sampled per hypothesis and step, S.
    :ivar max_length: frames at 10 Hz (30 s); a model of r frames per step runs ceil(max_length / r) steps.
    :ivar seed: of the search's noise (a row's noise does not depend on the batching).
    :ivar temperature: of the mixture: < 1 sharpens (weights^(1/t), scales * t).
    :ivar sigma_scale: multiplies the Gaussians' scales alone (the component draw unchanged).
    :ivar shared_noise: one normal per joint and step, shared by the step's r frames (no jitter inside a step).
    :ivar length_normalised: rank the W motions by log likelihood per frame (true) or in total (the paper).
    :ivar end: ``flag`` (each candidate draws its own active flag), ``flag_per_hypothesis`` (one
        draw per hypothesis and step, as in ancestral sampling) or ``duration`` (at the length the
        model's duration head predicts; needs ``net.duration_head``).
    """

    width: int = 5
    samples: int = 10
    max_length: int = 300
    seed: int = 0
    temperature: float = 1.0
    sigma_scale: float = 1.0
    shared_noise: bool = False
    length_normalised: bool = False
    end: str = "flag"

    def __post_init__(self) -> None:
        for name in ("width", "samples", "max_length"):
            self._integer(name, 1)
        self._integer("seed", 0)
        self._number("temperature", 0.0, low_open=True)
        self._number("sigma_scale", 0.0, low_open=True)
        self._flag("shared_noise")
        self._flag("length_normalised")
        self._choice("end", MOTION_ENDS)


@dataclass
class TokenGenerationConfig(CheckedConfig):
    """How the token model writes W motions for a sentence (``model.generation``).

    :ivar strategy: ``beam`` (the W most likely token sequences, exact log probabilities, as motion
        to language decodes) or ``sample`` (W top-k / nucleus samples, ranked by log probability).
    :ivar width: W motions.
    :ivar max_length: tokens, EOS included (a token is ``stride`` frames of 10 Hz).
    :ivar min_length: tokens before EOS may end a motion.
    :ivar temperature: of the token softmax.
    :ivar top_k: sampling from the k most likely codes only (0: no cut).
    :ivar top_p: nucleus: sampling from the smallest set of codes holding this share of the probability.
    :ivar seed: of the sampling (per input and step, so independent of the batching).
    :ivar repeat_penalty: sampling: taken from the log probability of the code drawn at the step
        before (0: none; the ranking keeps the model's own log probabilities).
    :ivar length_penalty: GNMT alpha for the final ranking (0: total log probability).
    :ivar end: ``eos`` (a motion ends where the model writes EOS) or ``duration`` (with a duration
        head: EOS is refused before ``1 - duration_slack`` times the predicted count of codes and
        forced at ``1 + duration_slack`` times it).
    :ivar steps: ``sentence`` (one motion for the whole sentence) or ``clauses`` (a sentence of
        several steps cut into a clause per step, :func:`~m2l_l2m.data.clauses.split_clauses`;
        each clause's motion written as a sentence of its own and the motions joined in order,
        :func:`~m2l_l2m.decoding.step_composition.compose_steps`).
    :ivar step_blend: frames (10 Hz) over which two successive steps' motions are cross-faded
        (``step_join=fade``) or the second settles onto its own (``settle``).
    :ivar step_join: ``fade`` (the end of one step's motion mixed into the start of the next,
        :func:`~m2l_l2m.decoding.step_composition.cross_fade`) or ``settle`` (the next starts where
        the last one was going and its offset from there fades out,
        :func:`~m2l_l2m.decoding.step_composition.settle`).
    :ivar step_rests: ``cut`` (where two steps meet, each step's rest before or after its action,
        as the rest head predicts it, is cut) or ``keep``.
    :ivar step_still: where two steps meet, the frames at each one's edge that stand still are cut
        too: those whose speed (:func:`~m2l_l2m.decoding.step_composition.frame_speed`, z-scored
        features) is below this (0: none cut).
    :ivar step_hold: in a sentence written a clause at a time, each step's holds inside its motion
        (runs of frames whose speed is below ``step_hold_speed``, touching neither end of the step)
        longer than this many frames are resampled to this many
        (:func:`~m2l_l2m.decoding.step_composition.shorten_holds`; 0: kept). The tokenizer's codes
        hold still where a recording moves slowly, and a hold as long as a step is read as one.
    :ivar step_hold_speed: the speed below which a frame of a step holds still (z-scored features;
        0.23 is the 90th percentile of the recordings' standing on ``small_steps``).
    :ivar rank: the order of each input's W motions (of each clause's, written a clause at a time):
        ``score`` (the token sequences' log probabilities) or ``consensus`` (the motion nearest to
        the others first, :mod:`~m2l_l2m.decoding.consensus`).
    :ivar candidates: with ``rank=consensus``, the motions drawn per input (at least ``width``; 0:
        ``width``), of which the ``width`` nearest to all the others are kept, nearest first.
    :ivar spread_draw: with a tokenizer that carries each motion's spread, the standard deviation
        of a log factor drawn for each of a sentence's motions but the first and multiplied into
        its whole predicted spread (its amplitude), so that the W motions differ in amplitude as
        recordings do; the first keeps the predicted spread (0: every motion keeps it).
    """

    strategy: str = "sample"
    width: int = 5
    max_length: int = 80
    min_length: int = 2
    temperature: float = 1.0
    top_k: int = 0
    top_p: float = 0.9
    seed: int = 0
    repeat_penalty: float = 0.0
    length_penalty: float = 0.0
    end: str = "duration"
    duration_slack: float = 0.15
    steps: str = "clauses"
    step_blend: int = 3
    step_join: str = "fade"
    step_rests: str = "cut"
    step_still: float = 0.0
    step_hold: int = 2
    step_hold_speed: float = 0.23
    rank: str = "score"
    candidates: int = 0
    spread_draw: float = 0.0

    def __post_init__(self) -> None:
        self._choice("end", TOKEN_ENDS)
        self._choice("rank", TOKEN_RANKS)
        self._choice("steps", TOKEN_STEPS)
        self._choice("step_rests", STEP_RESTS)
        self._choice("step_join", STEP_JOINS)
        if not (isinstance(self.duration_slack, (int, float)) and 0.0 <= self.duration_slack < 1.0):
            raise ConfigError(f"{self.prefix}.duration_slack must be in [0, 1), got {self.duration_slack!r}")
        self._choice("strategy", TOKEN_STRATEGIES)
        integers = (("width", 1), ("max_length", 1), ("min_length", 0), ("top_k", 0), ("seed", 0), ("step_blend", 0),
                    ("candidates", 0), ("step_hold", 0))  # fmt: skip
        for name, low in integers:
            self._integer(name, low)
        self._number("temperature", 0.0, low_open=True)
        self._number("top_p", 0.0, 1.0, low_open=True)
        self._number("repeat_penalty", 0.0)
        self._number("length_penalty", 0.0)
        self._number("spread_draw", 0.0)
        self._number("step_still", 0.0)
        self._number("step_hold_speed", 0.0, low_open=True)
        if self.min_length >= self.max_length:
            raise ConfigError(f"{self.prefix}.min_length ({self.min_length}) must be below max_length "
                              f"({self.max_length})")  # fmt: skip
        if self.candidates and (self.rank != "consensus" or self.candidates < self.width):
            raise ConfigError(f"{self.prefix}.candidates ({self.candidates}) needs rank=consensus and at least "
                              f"width ({self.width}) motions, or 0")  # fmt: skip


SCHEMAS: dict[str, type[CheckedConfig]] = {
    "description": DescriptionConfig,
    "mixture": MotionGenerationConfig,
    "tokens": TokenGenerationConfig,
}


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore as the ``decoding`` group (``description``,
    ``mixture``, ``tokens``), which the model configs name in their defaults lists. Idempotent."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    for name, schema in SCHEMAS.items():
        store.store(group="decoding", name=name, node=schema)
